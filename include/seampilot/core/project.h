// The SeamPilot project file (.seampilot, cv::FileStorage YAML; docs/file-formats.md, "Project
// files"): the inputs of a seam-to-path job (capture mode, images, rig, hand-eye, flange), the
// pipeline, the seams (their pixels, or the picks that make them), the path parameters and the
// results. File references are stored relative to the project file's folder and come back
// absolute. Reading never throws; errors name the file and the key. Writing is atomic.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/seams.h"
#include "seampilot/core/transform.h"
#include "seampilot/core/weld_path.h"
#include "seampilot/core/workflow.h"

namespace seampilot {

inline constexpr int kProjectFormatVersion = 1;

// One seam as the project stores it.
struct ProjectSeam {
  int id = 0;
  cv::Scalar colour;  // BGR
  Seam::Origin origin = Seam::Origin::Edge;
  std::optional<SeamPick> pick;     // the seed click or area that made an Edge seam (input pixels)
  std::vector<cv::Point> pixels;    // empty: re-made from `pick` once the pipeline has run
  std::vector<cv::Point> vertices;  // Drawn: the points the operator drew through (polyline)

  bool operator==(const ProjectSeam& other) const;
};

// "One camera moved by the robot between two captures": the flange poses read back at the two
// captures (files.left / files.right are the two views, files.rig a two-camera rig folder whose
// left camera M1 D1 is the camera, files.handeye its F_T_C). Written as capture_mode
// "moved_camera" with the poses inline; files.mode stays kStereo (the views are a stereo pair).
struct MovedCameraCapture {
  Isometry3 world_from_flange_first = Isometry3::Identity();   // W_T_F1, at view 1
  Isometry3 world_from_flange_second = Isometry3::Identity();  // W_T_F2, at view 2
};

struct Project {
  JobFiles files;  // absolute paths once read
  std::optional<MovedCameraCapture> moved_camera;
  Pipeline pipeline;
  PathParameters parameters;
  int click_radius = 8;
  cv::Size seam_image_size;  // size of the image the seams were picked on (0x0 without seams)
  std::vector<ProjectSeam> seams;
  std::vector<SeamPath> results;  // as computed (dense_camera_points are not stored)
};

// The rig of a moved-camera job: `camera` (its size filled from `image_size` when 0x0) moved
// between W_T_F1 and W_T_F2 (movedCameraRig(), minimum baseline `min_baseline_mm`), F_T_C as
// the hand-eye and W_T_F1 as the flange pose, so paths come out in the world frame. The error
// is movedCameraRig()'s (it names the pose, or the baseline and its minimum).
Result<JobRig> movedCameraJobRig(PinholeCamera camera, cv::Size image_size, const Isometry3& flange_from_camera,
                                 const MovedCameraCapture& capture, double min_baseline_mm = 1.0);
// A project's inputs into `job`: SeamJob::loadInputs(), or for a moved-camera project the left
// camera of files.rig, files.handeye and both views through movedCameraJobRig().
Status loadProjectInputs(const Project& project, SeamJob& job);

Result<Project> readProject(const std::filesystem::path& file);
// Refuses (writing nothing) an invalid pipeline or parameters, or an empty rig path; a
// moved-camera project also needs files.mode kStereo and a hand-eye file.
Status writeProject(const std::filesystem::path& file, const Project& project);
// The YAML text writeProject() writes, for autosave comparisons.
Result<std::string> projectToYaml(const std::filesystem::path& file, const Project& project);

// The seams of a SeamSet with the picks that made them (by seam id).
std::vector<ProjectSeam> projectSeamsFrom(const SeamSet& seams, const std::map<int, SeamPick>& picks);

// Rebuilds `seams` (on `edges`, the reference view's edge image) from a project: seams with
// pixels get exactly those pixels, id and colour; seams with only a pick are picked again
// through `job` (which must have a complete pipeline). The SeamSet's history is cleared.
Status restoreProjectSeams(const std::vector<ProjectSeam>& saved, SeamJob& job);

}  // namespace seampilot
