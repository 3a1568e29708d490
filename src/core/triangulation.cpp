#include "seampilot/core/triangulation.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace seampilot {

namespace {

using Jacobian43 = Eigen::Matrix<double, 4, 3>;

// Eq. 12 with the seed's typos fixed: from x p3^T X~ = p1^T X~ and y p3^T X~ = p2^T X~,
//   (x p3 - p1)^T X = p14 - x p34,   (y p3 - p2)^T X = p24 - y p34   (p_i: first 3 entries of row i).
void linearRows(const ProjectionMatrix& projection, const Eigen::Vector2d& pixel, int first_row, Jacobian43& b_matrix,
                Eigen::Vector4d& b_vector) {
  for (int row = 0; row < 2; ++row) {
    b_matrix.row(first_row + row) = pixel[row] * projection.block<1, 3>(2, 0) - projection.block<1, 3>(row, 0);
    b_vector[first_row + row] = projection(row, 3) - pixel[row] * projection(2, 3);
  }
}

// Eigen's closed-form (cofactor) 3x3 inverse: several times faster than a pivoting
// factorisation at this size; the matrices solved here are symmetric positive definite
// unless the rays are parallel (then the result is not finite).
Eigen::Vector3d solve3(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& rhs) {
  return matrix.inverse() * rhs;
}

// Eq. 15, X = B^+ b. B has full column rank unless the rays are parallel, and then
// B^+ = (B^T B)^-1 B^T: the 3x3 normal equations are far cheaper than an SVD of B.
Eigen::Vector3d linearSolve(const ProjectionMatrix& left_projection, const ProjectionMatrix& right_projection,
                            const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel) {
  Jacobian43 b_matrix;
  Eigen::Vector4d b_vector;
  linearRows(left_projection, left_pixel, 0, b_matrix, b_vector);
  linearRows(right_projection, right_pixel, 2, b_matrix, b_vector);
  const Eigen::Matrix3d normal = b_matrix.transpose() * b_matrix;
  return solve3(normal, b_matrix.transpose() * b_vector);
}

// Local model of the reprojection cost sum_k r_k^2 at one position (gradient and Hessian
// halved), accumulated without forming the 4x3 Jacobian: r = pi(P X~) - x per coordinate,
// d pi / dX = (m_row - pi m3) / h3 with h = M X + p4 and m_row the rows of M.
struct NormalEquations {
  Eigen::Matrix3d gauss_newton = Eigen::Matrix3d::Zero();  // J^T J
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();       // J^T J + sum_k r_k Hess(pi_k), the exact one
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();      // J^T r
  double cost = 0.0;                                       // r^T r
};

inline void addView(const Eigen::Matrix3d& block_transpose, const Eigen::Vector3d& p4, const Eigen::Vector3d& position,
                    const Eigen::Vector2d& pixel, NormalEquations& normal) {
  const Eigen::Vector3d h = block_transpose.transpose() * position + p4;
  const double inverse_h3 = 1.0 / h.z();
  Eigen::Vector3d view_gradient = Eigen::Vector3d::Zero();
  for (int row = 0; row < 2; ++row) {
    const double projected = h[row] * inverse_h3;
    const double residual = projected - pixel[row];
    const Eigen::Vector3d gradient = (block_transpose.col(row) - projected * block_transpose.col(2)) * inverse_h3;
    normal.gauss_newton.noalias() += gradient * gradient.transpose();
    view_gradient += residual * gradient;
    normal.cost += residual * residual;
  }
  normal.gradient += view_gradient;
  // Hess(pi) = -(grad pi m3^T + m3 grad pi^T) / h3, so sum_rows r Hess(pi) = -(s m3^T + m3 s^T) / h3.
  const Eigen::Matrix3d second_order = (view_gradient * block_transpose.col(2).transpose()) * inverse_h3;
  normal.hessian -= second_order + second_order.transpose();
}

// Positive definiteness of a symmetric 3x3 matrix by its leading principal minors.
bool isPositiveDefinite(const Eigen::Matrix3d& m) {
  return m(0, 0) > 0 && m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0) > 0 && m.determinant() > 0;
}

std::string formatPoint(const Eigen::Vector3d& point) {
  return detail::concat("(", point.x(), ", ", point.y(), ", ", point.z(), ")");
}

}  // namespace

void TriangulationOptions::check() const {
  SP_CHECK_GT(max_iterations, 0, "TriangulationOptions::max_iterations");
  SP_CHECK(std::isfinite(step_tolerance) && step_tolerance >= 0,
           "TriangulationOptions::step_tolerance = ", step_tolerance);
  SP_CHECK(std::isfinite(min_ray_angle_rad) && min_ray_angle_rad >= 0,
           "TriangulationOptions::min_ray_angle_rad = ", min_ray_angle_rad);
}

Result<StereoTriangulator> StereoTriangulator::create(const ProjectionMatrix& left_projection,
                                                      const ProjectionMatrix& right_projection,
                                                      const TriangulationOptions& options) {
  options.check();
  StereoTriangulator triangulator;
  triangulator.options_ = options;
  const double min_sin_angle = std::sin(std::min(options.min_ray_angle_rad, std::numbers::pi / 2));
  triangulator.min_sin_angle_squared_ = min_sin_angle * min_sin_angle;
  const struct {
    const char* name;
    const ProjectionMatrix& projection;
    View& view;
  } views[] = {{"left", left_projection, triangulator.left_}, {"right", right_projection, triangulator.right_}};
  for (const auto& [name, projection, view] : views) {
    if (!projection.allFinite()) {
      return Status::error(detail::concat(name, " projection matrix has a non-finite entry"));
    }
    const Eigen::Matrix3d block = projection.leftCols<3>();
    const double det = block.determinant();
    // Scale-free test: |det M| / (|m1| |m2| |m3|) is 1 for orthogonal rows, 0 when singular.
    const double row_product = block.row(0).norm() * block.row(1).norm() * block.row(2).norm();
    const double det_ratio = row_product > 0 ? std::abs(det) / row_product : 0.0;
    if (!(det_ratio > 1e-12)) {
      return Status::error(detail::concat(name, " projection matrix is degenerate: its left 3x3 block is singular (",
                                          "|det| / row norms = ", det_ratio, "), a camera at infinity"));
    }
    view.projection = projection;
    view.block_transpose = block.transpose();
    view.p4 = projection.col(3);
    view.block_inverse = block.inverse();
    view.centre = -view.block_inverse * projection.col(3);
    view.depth_scale = (det > 0 ? 1.0 : -1.0) / block.row(2).norm();
  }
  const double baseline = (triangulator.left_.centre - triangulator.right_.centre).norm();
  const double scale = std::max({1.0, triangulator.left_.centre.norm(), triangulator.right_.centre.norm()});
  if (!(baseline > 1e-9 * scale)) {
    return Status::error(detail::concat("zero baseline: both cameras have their centre at ",
                                        formatPoint(triangulator.left_.centre),
                                        " mm; two views from one centre cannot triangulate"));
  }
  return triangulator;
}

double StereoTriangulator::depth(const View& view, const Eigen::Vector3d& position) {
  return view.depth_scale * (view.projection.block<1, 3>(2, 0).dot(position) + view.projection(2, 3));
}

Eigen::Vector3d StereoTriangulator::triangulateLinear(const Eigen::Vector2d& left_pixel,
                                                      const Eigen::Vector2d& right_pixel) const {
  return linearSolve(left_.projection, right_.projection, left_pixel, right_pixel);
}

Eigen::Vector4d StereoTriangulator::reprojectionResidual(const Eigen::Vector3d& position,
                                                         const Eigen::Vector2d& left_pixel,
                                                         const Eigen::Vector2d& right_pixel) const {
  Eigen::Vector4d residual;
  residual << (left_.projection * position.homogeneous()).hnormalized() - left_pixel,
      (right_.projection * position.homogeneous()).hnormalized() - right_pixel;
  return residual;
}

double StereoTriangulator::rayGap(const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel) const {
  const Eigen::Vector3d left_direction = left_.block_inverse * left_pixel.homogeneous();
  const Eigen::Vector3d right_direction = right_.block_inverse * right_pixel.homogeneous();
  const Eigen::Vector3d normal = left_direction.cross(right_direction);
  return std::abs((right_.centre - left_.centre).dot(normal)) / normal.norm();
}

Result<TriangulatedPoint> StereoTriangulator::triangulate(const Eigen::Vector2d& left_pixel,
                                                          const Eigen::Vector2d& right_pixel) const {
  if (!left_pixel.allFinite() || !right_pixel.allFinite()) {
    return Status::error(detail::concat("non-finite pixel: left (", left_pixel.x(), ", ", left_pixel.y(), "), right (",
                                        right_pixel.x(), ", ", right_pixel.y(), ")"));
  }
  // Back-projected rays C + s M^-1 x~: their angle decides whether the point is finite.
  const Eigen::Vector3d left_direction = left_.block_inverse * left_pixel.homogeneous();
  const Eigen::Vector3d right_direction = right_.block_inverse * right_pixel.homogeneous();
  const Eigen::Vector3d normal = left_direction.cross(right_direction);
  const double normal_squared = normal.squaredNorm();
  const double direction_product = left_direction.squaredNorm() * right_direction.squaredNorm();
  if (!(normal_squared >= min_sin_angle_squared_ * direction_product) || normal_squared == 0) {
    const double angle = std::asin(std::min(1.0, std::sqrt(normal_squared / direction_product)));
    return Status::error(detail::concat("rays are parallel (angle ", angle, " rad < ", options_.min_ray_angle_rad,
                                        " rad): the point is at infinity or the pixels do not correspond"));
  }
  const double normal_norm = std::sqrt(normal_squared);

  TriangulatedPoint result;
  result.ray_gap_mm = std::abs((right_.centre - left_.centre).dot(normal)) / normal_norm;

  Eigen::Vector3d position = linearSolve(left_.projection, right_.projection, left_pixel, right_pixel);
  if (!position.allFinite()) {
    return Status::error("linear triangulation is singular (rays parallel to working precision)");
  }

  // Minimise the 4 squared reprojection residuals. Newton steps on the exact Hessian while
  // it is positive definite (quadratic convergence from the linear start: usually two
  // solves); once a step raises the cost, Levenberg-Marquardt on J^T J for the rest.
  const auto evaluate = [&](const Eigen::Vector3d& at) {
    NormalEquations normal_equations;
    addView(left_.block_transpose, left_.p4, at, left_pixel, normal_equations);
    addView(right_.block_transpose, right_.p4, at, right_pixel, normal_equations);
    normal_equations.hessian += normal_equations.gauss_newton;
    return normal_equations;
  };
  NormalEquations current = evaluate(position);
  const double tolerance_squared = options_.step_tolerance * options_.step_tolerance;
  double lambda = 0.0;
  bool newton = true;
  bool converged = !(current.cost > 0);  // an exact fit needs no refinement
  for (int iteration = 0; iteration < options_.max_iterations && !converged; ++iteration) {
    Eigen::Matrix3d damped = current.gauss_newton;
    if (newton && lambda == 0 && isPositiveDefinite(current.hessian)) {
      damped = current.hessian;
    } else {
      damped.diagonal() *= 1.0 + lambda;
    }
    const Eigen::Vector3d step = -solve3(damped, current.gradient);
    if (!step.allFinite()) {
      lambda = lambda > 0 ? lambda * 10.0 : 1e-4;
      continue;
    }
    // The decrease the local quadratic model predicts for this step.
    const double predicted_decrease = -(2.0 * step.dot(current.gradient) + step.dot(current.hessian * step));
    // Converged when the step is below tolerance (|step| <= tol (1 + |X|), compared
    // squared), or when its predicted change is below what the cost itself can resolve
    // (the residuals are differences of ~1000 px numbers). The step is then taken without
    // evaluating again: Newton and Gauss-Newton steps come from the gradient, which stays
    // accurate where cost comparisons no longer are.
    if (step.squaredNorm() <= tolerance_squared * (1.0 + position.squaredNorm()) ||
        std::abs(predicted_decrease) <= 1e-10 * current.cost + 1e-20) {
      current.cost = std::max(0.0, current.cost - predicted_decrease);
      position += step;
      converged = true;
      break;
    }
    const NormalEquations trial = evaluate(position + step);
    if (std::isfinite(trial.cost) && trial.cost <= current.cost) {
      position += step;
      current = trial;
      lambda = lambda > 1e-6 ? lambda * 0.1 : 0.0;
    } else {
      newton = false;
      lambda = lambda > 0 ? lambda * 10.0 : 1e-4;
    }
  }

  if (!converged) {
    return Status::error(detail::concat("triangulation did not converge in ", options_.max_iterations,
                                        " iterations (RMS residual ", std::sqrt(current.cost / 4.0), " px at ",
                                        formatPoint(position), " mm): the pixels probably do not correspond"));
  }

  const double left_depth = depth(left_, position);
  const double right_depth = depth(right_, position);
  if (!(left_depth > 0) || !(right_depth > 0)) {
    const bool left_behind = !(left_depth > 0);
    return Status::error(detail::concat("triangulated point ", formatPoint(position), " mm is behind the ",
                                        left_behind ? "left" : "right", " camera (depth ",
                                        left_behind ? left_depth : right_depth, " mm)"));
  }
  result.position = position;
  result.residual_px = std::sqrt(current.cost / 4.0);
  return result;
}

std::vector<Result<TriangulatedPoint>> StereoTriangulator::triangulateBatch(
    const std::vector<Eigen::Vector2d>& left_pixels, const std::vector<Eigen::Vector2d>& right_pixels) const {
  SP_CHECK_EQ(left_pixels.size(), right_pixels.size(), "left and right pixel lists must pair up");
  std::vector<Result<TriangulatedPoint>> results;
  results.reserve(left_pixels.size());
  for (size_t i = 0; i < left_pixels.size(); ++i) results.push_back(triangulate(left_pixels[i], right_pixels[i]));
  return results;
}

Eigen::Vector3d triangulateLinear(const ProjectionMatrix& left_projection, const ProjectionMatrix& right_projection,
                                  const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel) {
  return linearSolve(left_projection, right_projection, left_pixel, right_pixel);
}

Result<TriangulatedPoint> triangulate(const ProjectionMatrix& left_projection, const ProjectionMatrix& right_projection,
                                      const Eigen::Vector2d& left_pixel, const Eigen::Vector2d& right_pixel,
                                      const TriangulationOptions& options) {
  auto triangulator = StereoTriangulator::create(left_projection, right_projection, options);
  if (!triangulator) return triangulator.status();
  return triangulator->triangulate(left_pixel, right_pixel);
}

}  // namespace seampilot
