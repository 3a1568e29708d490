// Depth and 3D uncertainty of a stereo measurement (docs/geometry-triangulation.md).
//
//   depthSigmaFromDisparity(): rectified parallel rig, Z = f b / d, so sigma_Z = Z^2 sigma_d / (f b).
//   triangulationCovariance(): first-order propagation of isotropic pixel noise through the
//     reprojection-optimal triangulation of triangulate(); the Jacobian dX/dx comes from the
//     implicit function theorem on the optimality condition J^T r = 0 (exact second derivatives).
#pragma once

#include <Eigen/Core>

#include "seampilot/core/error.h"
#include "seampilot/core/triangulation.h"

namespace seampilot {

// Z^2 sigma_d / (f b). Contract: all arguments finite and > 0.
double depthSigmaFromDisparity(double depth_mm, double focal_px, double baseline_mm, double sigma_disparity_px);

// d position / d (u_left, v_left, u_right, v_right) at the refined point `position` (the
// minimiser of the reprojection error for these pixels, as triangulate() returns it).
// Contract: finite inputs, `position` in front of both cameras.
Eigen::Matrix<double, 3, 4> triangulationJacobian(const ProjectionMatrix& left_projection,
                                                  const ProjectionMatrix& right_projection,
                                                  const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel,
                                                  const Eigen::Vector3d& position);

// Covariance (mm^2) of the triangulated point for independent pixel noise of sigma_px on
// each of the 4 coordinates: A sigma^2 A^T with A = triangulationJacobian(). An error when
// triangulate() fails for these pixels. Contract: sigma_px finite and > 0.
Result<Eigen::Matrix3d> triangulationCovariance(const ProjectionMatrix& left_projection,
                                                const ProjectionMatrix& right_projection,
                                                const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel,
                                                double sigma_px);

// Standard deviation (mm) along a direction: sqrt(a^T C a / a^T a). Contract: `axis`
// non-zero and finite, `covariance` finite.
double sigmaAlongAxis(const Eigen::Matrix3d& covariance, const Eigen::Vector3d& axis);

}  // namespace seampilot
