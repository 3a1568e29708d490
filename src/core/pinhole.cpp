#include "seampilot/core/pinhole.h"

#include <Eigen/LU>
#include <cmath>
#include <string>

namespace seampilot {

Status PinholeCamera::validate() const {
  auto bad = [](const std::string& name, double value, const char* rule) {
    return Status::error(detail::concat(name, " = ", value, ": ", rule));
  };
  if (width <= 0) return bad("image_width", width, "must be > 0");
  if (height <= 0) return bad("image_height", height, "must be > 0");
  if (!std::isfinite(fx) || fx <= 0) return bad("fx", fx, "must be finite and > 0");
  if (!std::isfinite(fy) || fy <= 0) return bad("fy", fy, "must be finite and > 0");
  if (!std::isfinite(cx)) return bad("cx", cx, "must be finite");
  if (!std::isfinite(cy)) return bad("cy", cy, "must be finite");
  if (!std::isfinite(skew)) return bad("skew", skew, "must be finite");
  for (size_t i = 0; i < distortion.size(); ++i) {
    if (!std::isfinite(distortion[i]))
      return bad("distortion[" + std::to_string(i) + "]", distortion[i], "must be finite");
  }
  return Status::ok();
}

Eigen::Matrix3d PinholeCamera::cameraMatrix() const {
  Eigen::Matrix3d k;
  k << fx, skew, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

bool PinholeCamera::hasDistortion() const {
  for (double coefficient : distortion) {
    if (coefficient != 0.0) return true;
  }
  return false;
}

PinholeCamera PinholeCamera::fromOpenCv(const cv::Mat& camera_matrix, const cv::Mat& distortion_coefficients,
                                        cv::Size image_size) {
  SP_CHECK(camera_matrix.rows == 3 && camera_matrix.cols == 3, "camera matrix must be 3x3");
  cv::Mat k;
  camera_matrix.convertTo(k, CV_64F);
  SP_CHECK(std::abs(k.at<double>(1, 0)) < 1e-12 && std::abs(k.at<double>(2, 0)) < 1e-12 &&
               std::abs(k.at<double>(2, 1)) < 1e-12 && std::abs(k.at<double>(2, 2) - 1.0) < 1e-9,
           "camera matrix must be upper triangular with K(2,2) = 1");
  PinholeCamera camera;
  camera.width = image_size.width;
  camera.height = image_size.height;
  camera.fx = k.at<double>(0, 0);
  camera.skew = k.at<double>(0, 1);
  camera.cx = k.at<double>(0, 2);
  camera.fy = k.at<double>(1, 1);
  camera.cy = k.at<double>(1, 2);
  if (!distortion_coefficients.empty()) {
    cv::Mat d;
    distortion_coefficients.reshape(1, 1).convertTo(d, CV_64F);
    const int count = d.cols;
    SP_CHECK(count == 4 || count == 5 || count >= 8, "distortion must have 4, 5, 8 or more coefficients, got ", count);
    for (int i = 0; i < count; ++i) {
      if (i < 8) {
        camera.distortion[static_cast<size_t>(i)] = d.at<double>(0, i);
      } else {
        SP_CHECK(d.at<double>(0, i) == 0.0, "thin-prism and tilt distortion terms are not supported");
      }
    }
  }
  return camera;
}

cv::Mat PinholeCamera::cameraMatrixCv() const {
  return (cv::Mat_<double>(3, 3) << fx, skew, cx, 0, fy, cy, 0, 0, 1);
}

cv::Mat PinholeCamera::distortionCv() const {
  const bool rational = distortion[5] != 0.0 || distortion[6] != 0.0 || distortion[7] != 0.0;
  cv::Mat d(1, rational ? 8 : 5, CV_64F);
  for (int i = 0; i < d.cols; ++i) d.at<double>(0, i) = distortion[static_cast<size_t>(i)];
  return d;
}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& normalized) const {
  const auto& [k1, k2, p1, p2, k3, k4, k5, k6] = distortion;
  const double x = normalized.x(), y = normalized.y();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d PinholeCamera::undistort(const Eigen::Vector2d& distorted) const {
  if (!hasDistortion()) return distorted;
  Eigen::Vector2d estimate = distorted;
  constexpr double kStep = 1e-7;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Vector2d residual = distort(estimate) - distorted;
    if (residual.squaredNorm() < 1e-26) break;
    Eigen::Matrix2d jacobian;
    for (int axis = 0; axis < 2; ++axis) {
      Eigen::Vector2d shifted = estimate;
      shifted[axis] += kStep;
      jacobian.col(axis) = (distort(shifted) - distort(estimate)) / kStep;
    }
    estimate -= jacobian.inverse() * residual;
  }
  return estimate;
}

Eigen::Vector2d PinholeCamera::project(const Eigen::Vector3d& camera_point) const {
  SP_CHECK(camera_point.z() > 0, "point behind the camera (z = ", camera_point.z(), ")");
  return pixelFromDistorted(distort(camera_point.head<2>() / camera_point.z()));
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d normalized = undistort(distortedFromPixel(pixel));
  return {normalized.x(), normalized.y(), 1.0};
}

Eigen::Vector2d PinholeCamera::pixelFromDistorted(const Eigen::Vector2d& distorted) const {
  return {fx * distorted.x() + skew * distorted.y() + cx, fy * distorted.y() + cy};
}

Eigen::Vector2d PinholeCamera::distortedFromPixel(const Eigen::Vector2d& pixel) const {
  const double y = (pixel.y() - cy) / fy;
  return {(pixel.x() - cx - skew * y) / fx, y};
}

}  // namespace seampilot
