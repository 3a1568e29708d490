// Touch-to-track stereo targets with distances (seed 001 §4.2.2, steps 1-7; docs/pilot.md):
//
//   1. the pilot clicks a point u_n of the left image I_t;
//   2. a tracking window W = u_n +- w (w = 4: 9 x 9);
//   3. Harris corners in W; fewer than three cancel the target;
//   4. a search window S = u_n + b +- s in the right image J_t, b the offset the rig gives a
//      point at the nominal distance (later: the target's last trusted offset);
//   5. pyramidal Lucas-Kanade (cv::calcOpticalFlowPyrLK) finds W in J_t inside S;
//   6. the distance from the match and the calibrated rig (triangulation.h), its sigma
//      (uncertainty.h); untrustworthy when |d_y| (the distance of the right match from the
//      epipolar line, the vertical offset on a rectified rig) exceeds the threshold;
//   7. Lucas-Kanade again from I_t to I_t+1 moves u_n; back to 2.
//
// States: tracked (measured and trustworthy), untrustworthy (tracked in the left image, the
// stereo match failed or is not trusted), lost (the left track failed: the target stays
// where it was lost until it is released), released (clicked again: reported for one
// frame, then dropped). Colours: green tracked, blue tracked within grasp distance,
// yellow untrustworthy, red lost.
//
// Images are the cameras' own (distorted) images; pixels are undistorted only for the
// geometry. No Qt; not thread-safe (one tracker per camera thread).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/transform.h"
#include "seampilot/core/triangulation.h"

namespace seampilot {

enum class TargetState { kTracked, kUntrustworthy, kLost, kReleased };
std::string toString(TargetState state);  // "tracked", "untrustworthy", "lost", "released"

enum class TargetColour { kGreen, kBlue, kYellow, kRed };
std::string toString(TargetColour colour);  // "green", ...
cv::Scalar toBgr(TargetColour colour);

struct TrackerOptions {
  int window_half = 4;  // w: the tracking window (2w + 1)^2 (Harris corners, click, overlay)
  // Lucas-Kanade's window half-size: 0 = window_half (the seed's 9 x 9). 7 (15 x 15) keeps
  // the track through the test's strong shake, where 9 x 9 lost a target now and then.
  int lk_window_half = 7;
  int search_half = 10;               // s: the stereo match must lie within +-s px of u + b
  double nominal_distance_mm = 1000;  // b for a new target: the rig's offset at this distance
  bool follow_disparity = true;       // b for later frames: the target's last trusted offset
  double dy_threshold_px = 1.5;       // |d_y| above this: untrustworthy
  double grasp_distance_mm = 1000;    // nearer than this: blue
  int min_corners = 3;                // step 3
  double harris_k = 0.04;
  double harris_threshold = 1e-6;  // absolute Harris response of a corner (cv::cornerHarris, 8-bit scale)
  int pyramid_levels = 3;          // LK pyramid levels above the image
  int lk_iterations = 30;
  double lk_epsilon = 0.01;
  double max_track_error = 25.0;          // LK's mean absolute window difference (grey levels) above this: failed
  double pixel_sigma = 0.3;               // matching noise per coordinate (px) for the distance sigma
  [[nodiscard]] Status validate() const;  // names the field
};

struct Target {
  int id = 0;  // 1, 2, ... in the order the pilot set them (cancelled clicks use no number)
  TargetState state = TargetState::kTracked;
  TargetColour colour = TargetColour::kGreen;
  cv::Point2d left;                  // position in the left image, px
  std::optional<cv::Point2d> right;  // stereo match in the right image (when found)
  double dy_px = 0.0;                // epipolar deviation of the match
  int corners = 0;                   // Harris corners in the tracking window this frame
  // Measurement (when the stereo match was found; kept from the last trusted frame otherwise:
  // `measured_frame` says which).
  std::optional<double> distance_mm;                       // |X|, from the left camera centre
  Eigen::Vector3d camera_point = Eigen::Vector3d::Zero();  // left camera frame, mm
  Eigen::Vector3d robot_point = Eigen::Vector3d::Zero();   // robot frame (robot_from_camera), mm
  double sigma_mm = 0.0;                                   // 1-sigma along the viewing ray
  long long measured_frame = -1;
  std::string note;           // why the last step failed, for the pilot
  cv::Point2d stereo_offset;  // b: right - left of the last trusted match (search centre)
  bool offset_known = false;
};

class StereoTracker {
 public:
  // The rig must validate and carry its image size. Errors name the problem; options that do
  // not validate are an error too.
  static Result<StereoTracker> create(const StereoRig& rig, const TrackerOptions& options = {});

  void setRobotFromCamera(const Isometry3& robot_from_camera) { robot_from_camera_ = robot_from_camera; }
  [[nodiscard]] const TrackerOptions& options() const { return options_; }

  // Steps 7 then 2-6 for every target on the new pair. CV_8UC1 or CV_8UC3, the rig's size
  // (an error otherwise, the targets untouched).
  Status processFrame(const cv::Mat& left, const cv::Mat& right);
  [[nodiscard]] long long frameIndex() const { return frame_index_; }

  // A click on the left image: inside the window of a live target it releases that target,
  // else it adds one (steps 1-6 on the current pair). Needs a processed frame.
  struct ClickResult {
    enum class Kind { kAdded, kReleased, kCancelled } kind = Kind::kCancelled;
    int id = 0;          // the added or released target
    std::string reason;  // why a click was cancelled
  };
  ClickResult click(const cv::Point2d& left_pixel);
  // Adds a target (an error says why it was cancelled: no frame yet, outside the image,
  // fewer than min_corners corners). Returns its id.
  Result<int> addTarget(const cv::Point2d& left_pixel);
  bool releaseTarget(int id);  // false when there is no live target with that id

  // Live targets, plus those released since the last frame (state kReleased).
  [[nodiscard]] const std::vector<Target>& targets() const { return targets_; }

  // Draws the windows in their colours, the distance on the frame, the number, and the list
  // of 3D robot positions with sigma at the bottom. `image` is the left view (BGR).
  void drawOverlay(cv::Mat& image) const;

 private:
  StereoTracker() = default;
  void measure(Target& target);
  int countCorners(const cv::Point2d& centre) const;
  cv::Size lkWindow() const;
  cv::Point2d predictedRight(const Target& target) const;
  TargetColour colourOf(const Target& target) const;

  StereoRig rig_;
  TrackerOptions options_;
  std::optional<StereoTriangulator> triangulator_;
  Eigen::Matrix3d fundamental_ = Eigen::Matrix3d::Zero();  // ideal right pixel^T F ideal left pixel = 0
  Isometry3 robot_from_camera_ = Isometry3::Identity();
  std::vector<cv::Mat> left_pyramid_, right_pyramid_;
  cv::Mat left_grey_;
  long long frame_index_ = -1;
  int next_id_ = 1;
  std::vector<Target> targets_;
  // Scratch buffers reused every frame.
  std::vector<cv::Point2f> points_, moved_;
  std::vector<unsigned char> status_;
  std::vector<float> errors_;
};

}  // namespace seampilot
