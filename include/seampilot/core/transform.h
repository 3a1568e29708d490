// Rigid transforms, named by what they map: `world_from_flange` maps flange
// coordinates to world coordinates (W_T_F in seed 000), so chains read right to left:
//   world_from_point = world_from_flange * flange_from_camera * camera_from_point  (eq. 10)
// Units: millimetres and radians inside the core; degrees only at file/UI boundaries.
#pragma once

#include <Eigen/Geometry>

namespace seampilot {

using Isometry3 = Eigen::Isometry3d;

// Builds an isometry from a rotation and a translation. Throws ContractError when the
// rotation is not orthonormal with determinant +1 (within `tolerance`).
Isometry3 makeIsometry(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, double tolerance = 1e-6);

// True when `rotation` is orthonormal with det +1 within `tolerance` (max abs error of
// R^T R - I, and |det - 1|).
bool isRotation(const Eigen::Matrix3d& rotation, double tolerance = 1e-6);

// Nearest rotation in the Frobenius sense (SVD projection); used to clean up matrices
// read from 6-digit text files before they are checked.
Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& matrix);

// W_T_P = W_T_F * F_T_C * C_T_P (seed 000 eq. 10).
inline Isometry3 worldFromPoint(const Isometry3& world_from_flange, const Isometry3& flange_from_camera,
                                const Isometry3& camera_from_point) {
  return world_from_flange * flange_from_camera * camera_from_point;
}

// Rotation angle (radians) of a_from_b^-1 * a_from_c: how far two rotations differ.
double rotationDistance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

double degToRad(double degrees);
double radToDeg(double radians);

}  // namespace seampilot
