// Eye-in-hand calibration F_T_C = flange_from_camera (seed 000 eq. 5; docs/calibration.md).
//
// From N samples (robot pose world_from_flange, the board seen by the camera): the board pose
// in each image by cv::solvePnP, the five cv::calibrateHandEye methods side by side (each
// with its reprojection error once world_from_board is averaged from it), then a joint
// Levenberg-Marquardt refinement of (flange_from_camera, world_from_board) that minimises
// the reprojection error of every corner in every image:
//   pixel_ij = project(((world_from_flange_i * flange_from_camera)^-1 * world_from_board) * P_j)
// started from the best method. Its covariance sigma^2 (J^T J)^-1 gives the standard
// deviations reported as the accuracy indicator; per-pose residuals compare each image's own
// board pose with the one the solution predicts.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seampilot/core/calibration_board.h"
#include "seampilot/core/error.h"
#include "seampilot/core/pinhole.h"
#include "seampilot/core/transform.h"

namespace seampilot {

struct HandEyeSample {
  std::string image;  // image file (relative to the samples file's folder), may be empty
  Isometry3 world_from_flange = Isometry3::Identity();
  std::vector<cv::Point2f> image_points;  // BoardSpec::objectPoints() order; empty: not detected
  // A partial (ChArUco) view: the objectPoints() index of each image point, ascending
  // (BoardDetection::point_ids); empty: image_points holds every board point.
  std::vector<int> point_ids;
};

// How well a set of robot poses constrains AX = XB (relative motions between all pose pairs).
struct PoseDiversity {
  int pose_count = 0;
  int pair_count = 0;
  int degenerate_pairs = 0;       // relative rotation < 2 deg: no rotation information
  double max_rotation_deg = 0.0;  // largest rotation between two poses
  double axis_spread_deg = 0.0;   // atan(sqrt(l2 / l1)) of the axes' scatter matrix: 0 = all parallel
  double translation_range_mm = 0.0;
  double score = 0.0;                 // 0..1: min(1, max_rotation / 30 deg) * min(1, axis_spread / 20 deg) *
                                      // min(1, poses / 10) * (1 - degenerate share / 2)
  std::vector<std::string> warnings;  // plain language, shown while collecting
};
PoseDiversity assessPoseDiversity(const std::vector<Isometry3>& world_from_flange);

struct HandEyeEstimate {
  std::string method;  // "Tsai", "Park", "Horaud", "Andreff", "Daniilidis", "refined"
  bool ok = false;
  std::string failure;  // why not ok
  Isometry3 flange_from_camera = Isometry3::Identity();
  Isometry3 world_from_board = Isometry3::Identity();
  double reprojection_rms_px = 0.0;    // all corners, all images
  double rotation_residual_deg = 0.0;  // RMS of the per-pose residuals below
  double translation_residual_mm = 0.0;
};

struct HandEyePoseResidual {
  std::string image;
  double rotation_deg = 0.0;  // this image's board pose vs the predicted one
  double translation_mm = 0.0;
  double reprojection_rms_px = 0.0;
};

struct HandEyeResult {
  std::vector<HandEyeEstimate> methods;  // the five OpenCV methods
  HandEyeEstimate refined;
  std::string best_method;  // lowest reprojection error among the five
  // The refinement never ends worse than its start, so this is true unless it failed.
  bool refined_at_least_as_good = false;
  std::vector<HandEyePoseResidual> per_pose;  // refined solution
  // One-sigma uncertainty of flange_from_camera (rotation: norm of the axis sigmas).
  double rotation_sigma_deg = 0.0;
  double translation_sigma_mm = 0.0;
  PoseDiversity diversity;
  std::vector<std::string> skipped;  // samples without a detection
};

struct HandEyeOptions {
  int min_poses = 3;
  int max_iterations = 50;
};

// Errors: fewer than min_poses samples with a detection, point counts not matching the board,
// two identical robot poses (naming both samples), solvePnP failing, every OpenCV method
// failing.
Result<HandEyeResult> calibrateHandEye(const PinholeCamera& camera, const BoardSpec& board,
                                       const std::vector<HandEyeSample>& samples, const HandEyeOptions& options = {});

// samples.yml (cv::FileStorage): board, sample_count, and per sample i: sample_i_image,
// sample_i_world_from_flange (4x4, mm), sample_i_image_points (Nx2, optional). The same file
// is the pose file given to `seampilot-cli calibrate handeye --poses`.
struct HandEyeSampleSet {
  std::string board;  // spec text, may be empty in a pose file
  std::vector<HandEyeSample> samples;
};
Status writeHandEyeSamples(const std::filesystem::path& file, const HandEyeSampleSet& set);
Result<HandEyeSampleSet> readHandEyeSamples(const std::filesystem::path& file);

std::string handEyeReportJson(const HandEyeResult& result);
std::string handEyeReportText(const HandEyeResult& result);

}  // namespace seampilot
