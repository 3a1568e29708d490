// Two-view triangulation on ideal (undistorted) pixels, seed 001 §3.3 (eqs. 11-15) plus a
// reprojection-optimal refinement. Maths and choices: docs/geometry-triangulation.md.
//
//   triangulateLinear(): X = B^+ b, the seed's linear least squares (eqs. 12-15).
//   triangulate():       linear start, then minimisation of the sum of squared reprojection
//                        errors in both views: Newton steps on the exact analytic Hessian while
//                        it is positive definite (usually 2 solves), Levenberg-Marquardt on
//                        J^T J (analytic Jacobian) once a step fails.
//
// The per-point path allocates nothing on success: StereoTriangulator checks the two
// projection matrices once; its triangulate() is the hot path for a seam.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "seampilot/core/error.h"

namespace seampilot {

// A 3x4 camera matrix P = K [R | t] mapping homogeneous world points to homogeneous ideal pixels.
using ProjectionMatrix = Eigen::Matrix<double, 3, 4>;

struct TriangulatedPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world frame of the projections, mm
  double residual_px = 0.0;  // RMS reprojection error over the 4 coordinates, after refinement
  double ray_gap_mm = 0.0;   // closest distance between the two back-projected rays (measured pixels)
};

struct TriangulationOptions {
  int max_iterations = 10;          // step computations after the linear start, rejected ones included
  double step_tolerance = 1e-10;    // converged when |step| <= step_tolerance * (1 + |X|) (or the
                                    // step's predicted cost change is below the cost's rounding)
  double min_ray_angle_rad = 1e-6;  // rays closer to parallel than this are rejected
  // Throws ContractError on a non-positive iteration count or negative tolerances.
  void check() const;
};

class StereoTriangulator {
 public:
  // An error when a matrix is non-finite or degenerate (singular 3x3 block: a camera at
  // infinity) or both cameras share one centre (zero baseline). Throws ContractError when
  // `options` do not check().
  static Result<StereoTriangulator> create(const ProjectionMatrix& left_projection,
                                           const ProjectionMatrix& right_projection,
                                           const TriangulationOptions& options = {});

  // Seed eqs. 12-15, no checks: for parallel rays the normal equations are singular and
  // the result is meaningless (triangulate() rejects that case first).
  [[nodiscard]] Eigen::Vector3d triangulateLinear(const Eigen::Vector2d& left_pixel,
                                                  const Eigen::Vector2d& right_pixel) const;

  // Linear start + refinement. Errors: non-finite pixel, rays (nearly) parallel, no
  // convergence within max_iterations (grossly mismatched pixels), the refined point behind
  // either camera. Allocates nothing on success.
  [[nodiscard]] Result<TriangulatedPoint> triangulate(const Eigen::Vector2d& left_pixel,
                                                      const Eigen::Vector2d& right_pixel) const;

  // One Result per pair (a bad pair does not stop the others). Throws ContractError when
  // the sizes differ.
  [[nodiscard]] std::vector<Result<TriangulatedPoint>> triangulateBatch(
      const std::vector<Eigen::Vector2d>& left_pixels, const std::vector<Eigen::Vector2d>& right_pixels) const;

  // Reprojection residual (projected - measured) of `position` in both views:
  // (u_left, v_left, u_right, v_right) in px.
  [[nodiscard]] Eigen::Vector4d reprojectionResidual(const Eigen::Vector3d& position, const Eigen::Vector2d& left_pixel,
                                                     const Eigen::Vector2d& right_pixel) const;

  // Distance (mm) between the lines back-projected through the two pixels.
  [[nodiscard]] double rayGap(const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel) const;

  [[nodiscard]] const ProjectionMatrix& leftProjection() const { return left_.projection; }
  [[nodiscard]] const ProjectionMatrix& rightProjection() const { return right_.projection; }
  [[nodiscard]] const Eigen::Vector3d& leftCentre() const { return left_.centre; }
  [[nodiscard]] const Eigen::Vector3d& rightCentre() const { return right_.centre; }

  // Depth of a world point along a camera's principal axis (mm, positive in front).
  [[nodiscard]] double leftDepth(const Eigen::Vector3d& position) const { return depth(left_, position); }
  [[nodiscard]] double rightDepth(const Eigen::Vector3d& position) const { return depth(right_, position); }

 private:
  struct View {
    ProjectionMatrix projection;
    Eigen::Matrix3d block_transpose;  // M^T: its columns are M's rows, contiguous for the hot path
    Eigen::Vector3d p4;               // P's last column
    Eigen::Matrix3d block_inverse;    // M^-1, M = P's left 3x3 block
    Eigen::Vector3d centre;           // -M^-1 p4
    double depth_scale = 0.0;         // sign(det M) / |m3|: depth = depth_scale * (P X~)_3
  };

  StereoTriangulator() = default;
  static double depth(const View& view, const Eigen::Vector3d& position);

  View left_;
  View right_;
  TriangulationOptions options_;
  double min_sin_angle_squared_ = 0.0;  // sin^2(options_.min_ray_angle_rad)
};

// Convenience wrappers building a StereoTriangulator for one pair.
Eigen::Vector3d triangulateLinear(const ProjectionMatrix& left_projection, const ProjectionMatrix& right_projection,
                                  const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel);
Result<TriangulatedPoint> triangulate(const ProjectionMatrix& left_projection, const ProjectionMatrix& right_projection,
                                      const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel,
                                      const TriangulationOptions& options = {});

}  // namespace seampilot
