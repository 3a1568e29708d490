// The seam-to-path workflow of seed 000 §3 in one place, shared by `seampilot-cli path` and the
// GUI so that both give identical numbers:
//   loadInputs   rig + images (PSVS complex image, or a stereo pair that is rectified), sizes checked
//   runPipeline  the processing pipeline on both views, down to the binary edge images
//   addPick      a seam picked by a seed click or an area, in pixels of the INPUT image (mapped
//                onto the rectified left image for a stereo pair)
//   correspond   the seed-based correspondence of every seam
//   computePaths the 3D weld path of every seam
// A SeamJob is cheap to copy (inputs and pipeline outputs are shared, immutable), so a worker
// thread can run a step on a copy and hand the copy back.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/correspondence.h"
#include "seampilot/core/error.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/rectification.h"
#include "seampilot/core/seams.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/weld_path.h"

namespace seampilot {

enum class CaptureMode { kPsvs, kStereo };
const char* captureModeName(CaptureMode mode);  // "psvs", "stereo"
Result<CaptureMode> captureModeFromString(const std::string& name);

// Files of one job. PSVS: rig = psvs.yml, complex. Stereo: rig = folder with intrinsics.yml and
// extrinsics.yml, left, right. handeye and flange go together (both empty: camera frame).
struct JobFiles {
  CaptureMode mode = CaptureMode::kPsvs;
  std::filesystem::path rig, complex, left, right, handeye, flange;
};

// The rig of a job: exactly one of psvs / stereo is set, as `mode` says.
struct JobRig {
  CaptureMode mode = CaptureMode::kPsvs;
  std::optional<PsvsParameters> psvs;
  std::optional<StereoRig> stereo;
  std::optional<Isometry3> flange_from_camera;  // F_T_C
  std::optional<Isometry3> world_from_flange;   // W_T_F
};

// Reads the rig files of `files` (no images). Errors name the file.
Result<JobRig> readJobRig(const JobFiles& files);

// A seam pick as the CLI's --seam / --area / --line / --arc give it, in input-image pixels.
// Lines and arcs are drawn (they need no edge): a line's end points, an arc's start, through
// and end points must lie on features both views show, and are matched by correlation
// (drawn_segment.h).
struct SeamPick {
  enum class Kind { kSeed, kArea, kLine, kArc };
  Kind kind = Kind::kSeed;
  cv::Point2d point;  // seed click, the area's corner, or the line's or arc's start
  cv::Size2d size;    // area only, both > 0
  int click_radius = 8;
  cv::Point2d end;  // line and arc
  // Arc only: a point on the arc between start and end (last, with a default, so that the
  // aggregate initialisations of the other kinds stay complete).
  cv::Point2d through = {};
};

// Parameters of the correspondence and the path (seed 000 §3 steps 6-7), as the CLI options.
struct PathParameters {
  int max_seeds = 20;  // 2..100
  int points = 100;    // 3..1000
  // A step seam's free ends are followed on the grey image for at most this many px where the
  // edge image lost them (docs/seam-to-path.md §3 step 0); 0: as picked. 0..10000.
  int follow_ends_px = 400;
  SeamProfile profile = SeamProfile::kAuto;
  DepthRange depth;
  [[nodiscard]] Status validate() const;
};
const char* profileOptionName(SeamProfile profile);  // "auto", "line", "bright", "step"
Result<SeamProfile> profileFromOptionName(const std::string& name);

// What loadInputs() made of the files, immutable.
struct JobInputs {
  JobRig rig;
  std::shared_ptr<const StereoRectifier> rectifier;  // stereo only
  cv::Mat reference_image;                           // complex image, or the rectified left image
  cv::Mat other_image;                               // complex image again, or the rectified right image
  std::string camera_frame;                          // name of the frame camera-frame paths are in
  [[nodiscard]] bool psvs() const { return rig.mode == CaptureMode::kPsvs; }
};

// The pipeline's outputs on both views; outputs[0] is the input (see Pipeline::run).
struct JobPipelineOutputs {
  std::vector<cv::Mat> reference, other;  // other is empty for a PSVS (one image)
  cv::Mat reference_edges, other_edges;   // the last outputs as one channel; set once complete
  [[nodiscard]] bool complete(const Pipeline& pipeline) const {
    return !reference.empty() && reference.size() == pipeline.steps.size() + 1;
  }
};

struct JobProgress {
  const std::atomic<bool>* cancel = nullptr;                          // checked between steps and seams
  std::function<void(std::size_t done, std::size_t count)> progress;  // on the working thread
};

class SeamJob {
 public:
  SeamJob() = default;

  // Reads the rig and the images, checks their sizes against each other and the rig, and
  // rectifies a stereo pair. Clears seams, pipeline outputs and results.
  Status loadInputs(const JobFiles& files);
  // The same from images already in memory (a camera capture). PSVS: `other` ignored.
  Status setInputs(const JobRig& rig, const cv::Mat& reference, const cv::Mat& other, const std::string& what);

  [[nodiscard]] bool hasInputs() const { return inputs_ != nullptr; }
  [[nodiscard]] const JobInputs& inputs() const;  // throws ContractError without inputs
  // Replaces the hand-eye and flange poses of the loaded rig (both or neither).
  void setPoses(std::optional<Isometry3> flange_from_camera, std::optional<Isometry3> world_from_flange);

  // gaussian 5 / 1.2 + canny 40/120, as config/pipelines/default.yml.
  static Pipeline defaultPipeline();
  // A new job starts with the default pipeline, as the CLI without --pipeline does: an
  // empty one would make the grey image the "edges" the operator picks on.
  Pipeline pipeline = defaultPipeline();

  // Runs every step on both views. Keeps the seams (their pixels stay as picked).
  Status runPipeline(const JobProgress& progress = {});
  // Runs step `index` (0-based) alone on both views from the outputs of the step before, which
  // must exist (index <= outputs().reference.size() - 1); later outputs are dropped.
  Status runPipelineStep(std::size_t index, const JobProgress& progress = {});
  [[nodiscard]] const JobPipelineOutputs& outputs() const;
  // After an edit of pipeline step `step` (0-based) and later: keeps outputs[0..step] (the input
  // and the outputs of the unchanged steps before it), drops the rest, the edges and results.
  void keepOutputsBefore(std::size_t step);
  [[nodiscard]] bool pipelineComplete() const { return outputs_ && outputs_->complete(pipeline); }

  // Seams live on the reference view's edge image (rectified left / complex).
  [[nodiscard]] SeamSet& seams() { return seams_; }
  [[nodiscard]] const SeamSet& seams() const { return seams_; }
  // Needs a complete pipeline. Errors: "--seam X,Y: ..." style text is the caller's; this names
  // the pick by its pixels.
  Status addPick(const SeamPick& pick, int* new_id = nullptr);
  // An input-image pixel in the reference view (identity for a PSVS).
  [[nodiscard]] cv::Point2d viewFromInput(const cv::Point2d& pixel) const;

  // Correspondence of every seam, in pick order. Needs a complete pipeline and a seam. Edge
  // seams: correspondSeam. Drawn lines and polylines (straight between their points): their
  // points matched by correlation, straight in 3D between them. Drawn arcs (a drawn seam whose
  // pixels leave the polyline through its points by more than a pixel): start, through and
  // end point matched (correspondDrawnArc; an arc by centre: its middle pixel), the 3D
  // circle through them.
  Status correspond(const PathParameters& parameters, const JobProgress& progress = {});
  // Paths from the correspondences (correspond() first, with the same parameters).
  Status computePaths(const PathParameters& parameters);

  [[nodiscard]] const std::vector<SeamCorrespondence>& correspondences() const { return correspondences_; }
  [[nodiscard]] const std::vector<int>& correspondenceSeamIds() const { return correspondence_ids_; }
  [[nodiscard]] const std::vector<SeamPath>& paths() const { return paths_; }
  // The correspondences with their seams' ids and colours, for path_io.h's writers.
  [[nodiscard]] std::vector<SeamMatches> matches() const;
  void clearResults();

  [[nodiscard]] std::unique_ptr<MatchGeometry> geometry(const DepthRange& depth) const;

 private:
  std::shared_ptr<const JobInputs> inputs_;
  std::shared_ptr<const JobPipelineOutputs> outputs_;
  SeamSet seams_;
  std::vector<SeamCorrespondence> correspondences_;
  std::vector<int> correspondence_ids_;
  std::vector<SeamPath> paths_;
};

// Reads an image as the workflow takes it (Pipeline::prepareInput). `what` names it in errors:
// "complex image FILE: no such file".
Result<cv::Mat> readWorkflowImage(const std::filesystem::path& file, const std::string& what);

}  // namespace seampilot
