// Direct linear transform calibration of one camera from a non-planar 3D target (seed 001
// §3.2, eqs. 3-10), and the decomposition of a projection matrix into K [R | t].
// Maths and choices: docs/geometry-triangulation.md.
//
//   calibrateDlt(): Hartley normalisation of both point sets, E p = 0 (eqs. 3-7) solved by
//     the SVD of E, denormalised, then decomposeProjection().
//   decomposeProjection(): scales P so |p3| = 1 and det M > 0, then eqs. 9-10 (theta,
//     alpha, beta, u0, v0, r1..r3, t). K = [alpha, -alpha cot(theta), u0; 0, beta / sin(theta), v0; 0, 0, 1].
#pragma once

#include <Eigen/Core>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/triangulation.h"

namespace seampilot {

// A target whose centred world points have smallest / largest singular value below this
// ratio is reported as coplanar (middle / largest: collinear). A planar target leaves the
// DLT's 12-vector undetermined; a target thinner than 0.1 % of its extent is, with real
// pixel noise, no better.
inline constexpr double kDltMinThicknessRatio = 1e-3;

struct CameraDecomposition {
  Eigen::Matrix3d camera_matrix = Eigen::Matrix3d::Identity();  // K with skew, K(2,2) = 1
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();       // camera_from_world, det +1
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();        // camera_from_world, mm
  // rad, the angle between the image axes (pi/2: no skew)
  double theta = 0.0;
  [[nodiscard]] Eigen::Vector3d centre() const { return -rotation.transpose() * translation; }  // world, mm
};

struct DltCalibration {
  ProjectionMatrix projection = ProjectionMatrix::Zero();  // |p3| = 1, det M > 0
  Eigen::Matrix3d camera_matrix = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double rms_reprojection_px = 0.0;        // sqrt(mean of per_point_error_px^2), as OpenCV reports
  std::vector<double> per_point_error_px;  // |projected - measured| per point, px
};

// Errors name the cause: mismatched sizes, fewer than 6 points, a non-finite value,
// coincident / collinear / coplanar world points, coincident pixels, a degenerate
// configuration (the 12-vector is not unique), points behind the calibrated camera.
Result<DltCalibration> calibrateDlt(const std::vector<Eigen::Vector3d>& world_points,
                                    const std::vector<Eigen::Vector2d>& pixels);

// Eqs. 9-10 on P (any scale and sign). An error when P is non-finite or its left 3x3
// block is singular.
Result<CameraDecomposition> decomposeProjection(const ProjectionMatrix& projection);

}  // namespace seampilot
