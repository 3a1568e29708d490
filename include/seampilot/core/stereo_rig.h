// Two-camera rig, in OpenCV stereo_calib's conventions: x_right = R * x_left + T, so
// (R, T) is right_from_left; T in millimetres. Points of a two-camera rig are reported
// in the left camera's (M1) frame.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "seampilot/core/pinhole.h"
#include "seampilot/core/transform.h"

namespace seampilot {

// What cv::stereoRectify returns, kept as read from extrinsics.yml.
struct StereoRectification {
  cv::Mat R1, R2;  // 3x3 rectifying rotations
  cv::Mat P1, P2;  // 3x4 projections in the rectified frames
  cv::Mat Q;       // 4x4 disparity-to-depth
};

struct StereoRig {
  PinholeCamera left;
  PinholeCamera right;
  Isometry3 right_from_left = Isometry3::Identity();
  std::optional<StereoRectification> rectification;

  // Names the problem: a camera's parameters, different image sizes, zero baseline,
  // a non-orthonormal R. Sizes of 0 x 0 for both cameras mean "not known" (stereo_calib's
  // files do not store them) and pass.
  [[nodiscard]] Status validate() const;

  [[nodiscard]] double baseline() const { return right_from_left.translation().norm(); }

  // cv::stereoRectify with CALIB_ZERO_DISPARITY and alpha = 0 (only valid pixels).
  [[nodiscard]] StereoRectification computeRectification() const;

  // 3x4 projection matrices on left-camera-frame points (ideal, undistorted pixels).
  [[nodiscard]] Eigen::Matrix<double, 3, 4> leftProjection() const;
  [[nodiscard]] Eigen::Matrix<double, 3, 4> rightProjection() const;
};

}  // namespace seampilot
