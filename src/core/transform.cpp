#include "seampilot/core/transform.h"

#include <Eigen/SVD>
#include <cmath>
#include <numbers>

#include "seampilot/core/error.h"

namespace seampilot {

bool isRotation(const Eigen::Matrix3d& rotation, double tolerance) {
  if (!rotation.allFinite()) return false;
  const double orthogonality_error =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthogonality_error <= tolerance && std::abs(rotation.determinant() - 1.0) <= tolerance;
}

Isometry3 makeIsometry(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, double tolerance) {
  SP_CHECK(isRotation(rotation, tolerance), "rotation is not orthonormal with det +1");
  SP_CHECK(translation.allFinite(), "translation is not finite");
  Isometry3 result = Isometry3::Identity();
  result.linear() = rotation;
  result.translation() = translation;
  return result;
}

Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& matrix) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(matrix, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double rotationDistance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  // Axis-angle magnitude: acos of the trace loses precision near 0.
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

double degToRad(double degrees) {
  return degrees * std::numbers::pi / 180.0;
}
double radToDeg(double radians) {
  return radians * 180.0 / std::numbers::pi;
}

}  // namespace seampilot
