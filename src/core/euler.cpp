#include "seampilot/core/euler.h"

#include <Eigen/Geometry>
#include <cmath>

namespace seampilot {
namespace {
constexpr double kGimbalLockThreshold = 1e-9;
}

Eigen::Matrix3d rotationFromSeedEuler(const SeedEuler& angles) {
  return (Eigen::AngleAxisd(angles.roll, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(angles.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(angles.yaw, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

SeedEuler seedEulerFromRotation(const Eigen::Matrix3d& r) {
  SeedEuler angles;
  // The seed indexes r from 1; Eigen from 0.
  const double r11 = r(0, 0), r12 = r(0, 1), r13 = r(0, 2);
  const double r21 = r(1, 0), r22 = r(1, 1), r23 = r(1, 2);
  const double r31 = r(2, 0);
  if (std::hypot(r11, r21) < kGimbalLockThreshold) {
    angles.roll = 0.0;
    angles.pitch = std::atan2(-r31, r11);
    angles.yaw = std::atan2(-r23, r22);
    return angles;
  }
  angles.roll = std::atan2(r21, r11);  // eq. 13
  const double c = std::cos(angles.roll), s = std::sin(angles.roll);
  angles.pitch = std::atan2(-r31, c * r11 + s * r21);             // eq. 14
  angles.yaw = std::atan2(s * r13 - c * r23, c * r22 - s * r12);  // eq. 15
  return angles;
}

Eigen::Matrix3d rotationFromVplusEuler(const VplusEuler& angles) {
  return (Eigen::AngleAxisd(angles.yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(angles.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(angles.roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

VplusEuler vplusEulerFromRotation(const Eigen::Matrix3d& r) {
  VplusEuler angles;
  const double sin_pitch = std::hypot(r(0, 2), r(1, 2));
  angles.pitch = std::atan2(sin_pitch, r(2, 2));
  if (sin_pitch < kGimbalLockThreshold) {
    // Rz(yaw) Ry(0 or pi) Rz(roll): only yaw +- roll is defined; put it all in roll.
    angles.yaw = 0.0;
    if (r(2, 2) > 0) {
      angles.roll = std::atan2(r(1, 0), r(0, 0));
    } else {
      // Ry(pi) Rz(roll) = [[-c, s, 0], [s, c, 0], [0, 0, -1]]
      angles.roll = std::atan2(r(0, 1), r(1, 1));
    }
    return angles;
  }
  angles.yaw = std::atan2(r(1, 2), r(0, 2));
  angles.roll = std::atan2(r(2, 1), -r(2, 0));
  return angles;
}

}  // namespace seampilot
