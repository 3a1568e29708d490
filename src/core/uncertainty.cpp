#include "seampilot/core/uncertainty.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace seampilot {

double depthSigmaFromDisparity(double depth_mm, double focal_px, double baseline_mm, double sigma_disparity_px) {
  SP_CHECK(std::isfinite(depth_mm) && depth_mm > 0, "depth_mm = ", depth_mm);
  SP_CHECK(std::isfinite(focal_px) && focal_px > 0, "focal_px = ", focal_px);
  SP_CHECK(std::isfinite(baseline_mm) && baseline_mm > 0, "baseline_mm = ", baseline_mm);
  SP_CHECK(std::isfinite(sigma_disparity_px) && sigma_disparity_px > 0, "sigma_disparity_px = ", sigma_disparity_px);
  return depth_mm * depth_mm * sigma_disparity_px / (focal_px * baseline_mm);
}

Eigen::Matrix<double, 3, 4> triangulationJacobian(const ProjectionMatrix& left_projection,
                                                  const ProjectionMatrix& right_projection,
                                                  const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel,
                                                  const Eigen::Vector3d& position) {
  SP_CHECK(left_projection.allFinite() && right_projection.allFinite(), "non-finite projection matrix");
  SP_CHECK(left_pixel.allFinite() && right_pixel.allFinite() && position.allFinite(), "non-finite pixel or position");
  // The refined X minimises E = 1/2 sum_k r_k^2, r_k = pi_k(X) - x_k, so g(X, x) = J^T r = 0.
  // Implicit function theorem: dX/dx = -(dg/dX)^-1 dg/dx with dg/dx = -J^T and
  // dg/dX = J^T J + sum_k r_k Hess(pi_k). With pi = h_c / h_3 and h = M X + p4:
  //   grad pi = (m_c - pi m_3) / h_3,   Hess pi = -(grad pi m_3^T + m_3 grad pi^T) / h_3.
  Eigen::Matrix<double, 4, 3> jacobian;
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  const ProjectionMatrix* projections[2] = {&left_projection, &right_projection};
  const Eigen::Vector2d* pixels[2] = {&left_pixel, &right_pixel};
  for (int view = 0; view < 2; ++view) {
    const ProjectionMatrix& projection = *projections[view];
    const Eigen::Vector3d h = projection.leftCols<3>() * position + projection.col(3);
    SP_CHECK(h.z() != 0, "position lies in the focal plane of the ", view == 0 ? "left" : "right", " camera");
    const Eigen::Vector3d m3 = projection.block<1, 3>(2, 0).transpose();
    for (int c = 0; c < 2; ++c) {
      const double projected = h[c] / h.z();
      const Eigen::Vector3d gradient = (projection.block<1, 3>(c, 0).transpose() - projected * m3) / h.z();
      const double residual = projected - (*pixels[view])[c];
      jacobian.row(2 * view + c) = gradient.transpose();
      hessian -= residual * (gradient * m3.transpose() + m3 * gradient.transpose()) / h.z();
    }
  }
  hessian += jacobian.transpose() * jacobian;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(hessian);
  SP_CHECK(lu.isInvertible(), "singular Hessian: the rays are parallel at this point");
  return lu.solve(jacobian.transpose());
}

Result<Eigen::Matrix3d> triangulationCovariance(const ProjectionMatrix& left_projection,
                                                const ProjectionMatrix& right_projection,
                                                const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel,
                                                double sigma_px) {
  SP_CHECK(std::isfinite(sigma_px) && sigma_px > 0, "sigma_px = ", sigma_px);
  auto point = triangulate(left_projection, right_projection, left_pixel, right_pixel);
  if (!point) return point.status();
  const Eigen::Matrix<double, 3, 4> jacobian =
      triangulationJacobian(left_projection, right_projection, left_pixel, right_pixel, point->position);
  return Eigen::Matrix3d(sigma_px * sigma_px * jacobian * jacobian.transpose());
}

double sigmaAlongAxis(const Eigen::Matrix3d& covariance, const Eigen::Vector3d& axis) {
  SP_CHECK(covariance.allFinite(), "non-finite covariance");
  SP_CHECK(axis.allFinite() && axis.squaredNorm() > 0, "axis must be finite and non-zero: (", axis.x(), ", ", axis.y(),
           ", ", axis.z(), ")");
  const double variance = axis.dot(covariance * axis) / axis.squaredNorm();
  return std::sqrt(std::max(0.0, variance));
}

}  // namespace seampilot
