// Camera and two-camera calibration (Zhang via OpenCV; docs/calibration.md): per-view
// errors, parameter standard deviations, coverage, dropping views, the stereo rig with
// rectification and epipolar error, and an explanation when the stereo error is far above
// the mono ones. Files: OpenCV calibration-sample YAML and ROS camera_info YAML for one
// camera; intrinsics.yml / extrinsics.yml (rig_io.h) for a rig; report.json and report.txt.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seampilot/core/calibration_board.h"
#include "seampilot/core/error.h"
#include "seampilot/core/pinhole.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/transform.h"

namespace seampilot {

// One image and what was found in it.
struct CalibrationView {
  std::string name;  // file name or label, used in messages and reports
  BoardDetection detection;
};

struct IntrinsicsOptions {
  // cv::calibrateCamera flags (CALIB_RATIONAL_MODEL, CALIB_FIX_K3, ...); 0: k1 k2 p1 p2 k3.
  int flags = 0;
  int min_views = 3;  // views with the board found
  int coverage_cols = 8;
  int coverage_rows = 6;
};

struct Coverage {
  int grid_cols = 0;
  int grid_rows = 0;
  double cell_fraction = 0.0;  // share of grid cells holding at least one detected point
  double area_fraction = 0.0;  // share of the image inside at least one board's outline
  cv::Mat cell_counts;         // grid_rows x grid_cols CV_32S, points per cell
};

// Order of IntrinsicsCalibration::std_deviations, as cv::calibrateCameraExtended returns it.
inline constexpr const char* kIntrinsicParameterNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3",
                                                           "k4", "k5", "k6", "s1", "s2", "s3", "s4", "tx", "ty"};

struct IntrinsicsCalibration {
  BoardSpec board;
  PinholeCamera camera;
  int flags = 0;
  double rms_px = 0.0;                       // cv::calibrateCamera's RMS over all points
  std::vector<std::string> view_names;       // views used, in order
  std::vector<double> per_view_rms_px;       // per used view
  std::vector<Isometry3> camera_from_board;  // per used view
  std::vector<double> std_deviations;        // 18 values, kIntrinsicParameterNames order
  std::vector<std::string> skipped_views;    // board not found
  Coverage coverage;
  std::vector<std::vector<cv::Point2f>> image_points;  // per used view (for re-solving)
  std::vector<std::vector<int>> point_ids;             // per used view, BoardDetection::point_ids
};

// Views whose board was not found are skipped (listed in skipped_views). Partial (ChArUco)
// detections use the board points their point_ids name. Errors: fewer than min_views views
// with the board, views of different image sizes (naming the view and the sizes), detections
// whose points do not match the board (count, ids out of range or not ascending, fewer than
// kMinPartialBoardPoints or all on one line), OpenCV failing.
Result<IntrinsicsCalibration> calibrateIntrinsics(const BoardSpec& board, const std::vector<CalibrationView>& views,
                                                  const IntrinsicsOptions& options = {});
// The same without the views named in `drop` (an error names a name that is not there).
Result<IntrinsicsCalibration> recalibrateWithout(const BoardSpec& board, const std::vector<CalibrationView>& views,
                                                 const std::vector<std::string>& drop,
                                                 const IntrinsicsOptions& options = {});

Coverage computeCoverage(const std::vector<std::vector<cv::Point2f>>& image_points, cv::Size image_size, int grid_cols,
                         int grid_rows, int board_cols, int board_rows);

// OpenCV calibration-sample YAML (samples/cpp/calibration.cpp): calibration_time,
// nr_of_frames, image_width, image_height, board_width, board_height, square_size, flags,
// camera_matrix, distortion_coefficients, avg_reprojection_error,
// per_view_reprojection_errors.
Status writeOpenCvCameraFile(const std::filesystem::path& file, const IntrinsicsCalibration& calibration);
struct CameraFile {
  PinholeCamera camera;
  double avg_reprojection_error_px = -1.0;  // -1 when the file does not say
  std::vector<double> per_view_reprojection_errors_px;
};
// Errors name the file and key; image_width / image_height are required.
Result<CameraFile> readOpenCvCameraFile(const std::filesystem::path& file);

// ROS camera_info YAML (camera_calibration_parsers): image_width, image_height,
// camera_name, camera_matrix, distortion_model (plumb_bob | rational_polynomial),
// distortion_coefficients, rectification_matrix, projection_matrix.
Status writeRosCameraInfo(const std::filesystem::path& file, const PinholeCamera& camera,
                          const std::string& camera_name);
Result<PinholeCamera> readRosCameraInfo(const std::filesystem::path& file);
// Either format, told apart by its keys.
Result<PinholeCamera> readCameraFile(const std::filesystem::path& file);

std::string intrinsicsReportJson(const IntrinsicsCalibration& calibration);
std::string intrinsicsReportText(const IntrinsicsCalibration& calibration);

// ---- Two cameras ----

struct StereoView {
  std::string name;  // pair label ("left01.jpg | right01.jpg")
  BoardDetection left;
  BoardDetection right;
};

struct StereoOptions {
  IntrinsicsOptions intrinsics;
  // true: cv::stereoCalibrate refines both cameras' intrinsics (CALIB_USE_INTRINSIC_GUESS),
  // starting from the mono results; false: CALIB_FIX_INTRINSIC.
  bool refine_intrinsics = true;
  // The explanation is given when the stereo RMS exceeds the combined mono RMS by this factor.
  double explain_ratio = 1.25;
};

struct StereoPairError {
  std::string name;
  double left_rms_px = 0.0;   // stereo solution's reprojection error in the left image
  double right_rms_px = 0.0;  // ... right image
  double epipolar_px = 0.0;   // mean |d_left| + |d_right| over the pair's points
  // This pair's own right_from_left (from its two mono board poses) against the rig's.
  double relative_rotation_deg = 0.0;
  double relative_translation_mm = 0.0;
};

struct StereoCalibration {
  BoardSpec board;
  StereoRig rig;                                // with rectification
  IntrinsicsCalibration left_mono, right_mono;  // on the pairs used
  double rms_px = 0.0;                          // cv::stereoCalibrate's RMS
  double mono_rms_px = 0.0;                     // both mono calibrations' points together
  // OpenCV stereo_calib's "average epipolar err": per point |d_left| + |d_right| (distance of
  // each undistorted point to the epipolar line of its partner), averaged over all points.
  double average_epipolar_error_px = 0.0;
  std::vector<StereoPairError> pairs;      // pairs used
  std::vector<std::string> skipped_pairs;  // board not found in both images (which one is said)
  cv::Mat essential, fundamental;
  // Plain-language lines: always a verdict; when rms_px > explain_ratio * mono_rms_px, the
  // pairs and parameters that explain it.
  std::vector<std::string> explanation;
};

// Partial (ChArUco) detections: each pair uses the corner ids found in both images; a pair
// with fewer than kMinPartialBoardPoints common corners (or all on one line) is skipped and
// listed. Errors: fewer than min_views usable pairs, different image sizes between or within
// cameras, OpenCV failing.
Result<StereoCalibration> calibrateStereo(const BoardSpec& board, const std::vector<StereoView>& views,
                                          const StereoOptions& options = {});

// Mean |d_left| + |d_right| of corresponding raw (distorted) pixels against the rig's epipolar
// geometry (undistorted, as stereo_calib does). Contract: equal sizes.
double averageEpipolarError(const StereoRig& rig, const std::vector<cv::Point2f>& left,
                            const std::vector<cv::Point2f>& right);

std::string stereoReportJson(const StereoCalibration& calibration);
std::string stereoReportText(const StereoCalibration& calibration);

// intrinsics.yml + extrinsics.yml (readStereoRig reads them), left.yml / right.yml (OpenCV
// sample style, the stereo-refined cameras), report.json, report.txt; each atomically.
Status writeStereoCalibration(const std::filesystem::path& dir, const StereoCalibration& calibration);

// Triangulates each pair's corners (undistorted, StereoTriangulator) in the left camera frame.
std::vector<Eigen::Vector3d> triangulateCorners(const StereoRig& rig, const std::vector<cv::Point2f>& left,
                                                const std::vector<cv::Point2f>& right);

}  // namespace seampilot
