// Pinhole camera with skew and OpenCV's distortion model (seed 001 eq. 2; OpenCV calib3d).
// Frame: OpenCV camera frame, x right, y down, z forward, origin at the optical centre.
//
//   normalized (x, y) = (X/Z, Y/Z)
//   distorted (x', y') = OpenCV radial (k1 k2 k3 / k4 k5 k6 rational) + tangential (p1 p2)
//   u = fx * x' + skew * y' + cx,   v = fy * y' + cy
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>

#include "seampilot/core/error.h"

namespace seampilot {

struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double skew = 0.0;
  // k1 k2 p1 p2 k3 k4 k5 k6, OpenCV order; unused trailing terms are zero.
  std::array<double, 8> distortion{};

  // Checks what a file or a caller can get wrong: positive focal lengths and size,
  // finite values. The message names the parameter.
  [[nodiscard]] Status validate() const;

  [[nodiscard]] Eigen::Matrix3d cameraMatrix() const;
  [[nodiscard]] bool hasDistortion() const;

  // From OpenCV matrices: K 3x3 (K(0,1) is the skew), D with 0, 4, 5, 8 (or more; extra
  // thin-prism/tilt terms must be zero) coefficients. Throws ContractError on bad shapes.
  static PinholeCamera fromOpenCv(const cv::Mat& camera_matrix, const cv::Mat& distortion_coefficients,
                                  cv::Size image_size);
  [[nodiscard]] cv::Mat cameraMatrixCv() const;  // 3x3 CV_64F
  [[nodiscard]] cv::Mat distortionCv() const;    // 1x5, or 1x8 when k4..k6 are used

  // Normalized image coordinates <-> distorted normalized coordinates.
  [[nodiscard]] Eigen::Vector2d distort(const Eigen::Vector2d& normalized) const;
  // Inverse of distort() by Gauss-Newton (converges to 1e-12 for the distortion levels of
  // real lenses; far better than a fixed 5-iteration fixed point).
  [[nodiscard]] Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const;

  // Pixel of a camera-frame point. Contract: point.z() > 0.
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& camera_point) const;
  // Ray through a pixel: (x, y, 1) with x, y the undistorted normalized coordinates.
  [[nodiscard]] Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;

  // Pixel of normalized undistorted coordinates without / with distortion.
  [[nodiscard]] Eigen::Vector2d pixelFromDistorted(const Eigen::Vector2d& distorted) const;
  [[nodiscard]] Eigen::Vector2d distortedFromPixel(const Eigen::Vector2d& pixel) const;
};

}  // namespace seampilot
