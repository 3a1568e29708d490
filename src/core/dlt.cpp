#include "seampilot/core/dlt.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace seampilot {

namespace {

// Hartley normalisation: centroid to the origin, mean distance sqrt(dim). Returns the
// (dim+1)x(dim+1) similarity, or a zero matrix when all points coincide.
template <int Dim>
Eigen::Matrix<double, Dim + 1, Dim + 1> normalisingTransform(const std::vector<Eigen::Matrix<double, Dim, 1>>& points) {
  Eigen::Matrix<double, Dim, 1> centroid = Eigen::Matrix<double, Dim, 1>::Zero();
  for (const auto& point : points) centroid += point;
  centroid /= static_cast<double>(points.size());
  double mean_distance = 0.0;
  for (const auto& point : points) mean_distance += (point - centroid).norm();
  mean_distance /= static_cast<double>(points.size());
  Eigen::Matrix<double, Dim + 1, Dim + 1> transform = Eigen::Matrix<double, Dim + 1, Dim + 1>::Zero();
  if (!(mean_distance > 0)) return transform;
  const double scale = std::sqrt(static_cast<double>(Dim)) / mean_distance;
  transform.template topLeftCorner<Dim, Dim>().setIdentity();
  transform.template topLeftCorner<Dim, Dim>() *= scale;
  transform.template topRightCorner<Dim, 1>() = -scale * centroid;
  transform(Dim, Dim) = 1.0;
  return transform;
}

}  // namespace

Result<CameraDecomposition> decomposeProjection(const ProjectionMatrix& projection) {
  if (!projection.allFinite()) return Status::error("projection matrix has a non-finite entry");
  ProjectionMatrix p = projection;
  const double determinant = p.leftCols<3>().determinant();
  const double p3_norm = p.block<1, 3>(2, 0).norm();
  const double row_product = p.block<1, 3>(0, 0).norm() * p.block<1, 3>(1, 0).norm() * p3_norm;
  if (!(row_product > 0) || !(std::abs(determinant) / row_product > 1e-12)) {
    return Status::error("projection matrix is degenerate: its left 3x3 block is singular");
  }
  // |p3| = 1 makes K(2,2) = 1; det M > 0 makes R a proper rotation (det K > 0 by construction).
  p /= (determinant > 0 ? p3_norm : -p3_norm);

  const Eigen::Vector3d p1 = p.block<1, 3>(0, 0).transpose();
  const Eigen::Vector3d p2 = p.block<1, 3>(1, 0).transpose();
  const Eigen::Vector3d p3 = p.block<1, 3>(2, 0).transpose();
  const double p14 = p(0, 3), p24 = p(1, 3), p34 = p(2, 3);

  // Eq. 9.
  const double u0 = p1.dot(p3);
  const double v0 = p2.dot(p3);
  const Eigen::Vector3d p1_cross_p3 = p1.cross(p3);
  const Eigen::Vector3d p2_cross_p3 = p2.cross(p3);
  const double cos_theta =
      std::clamp(-p1_cross_p3.dot(p2_cross_p3) / (p1_cross_p3.norm() * p2_cross_p3.norm()), -1.0, 1.0);
  const double theta = std::acos(cos_theta);
  const double sin_theta = std::sin(theta);
  const double alpha = std::sqrt(std::max(0.0, p1.squaredNorm() - u0 * u0)) * sin_theta;
  const double beta = std::sqrt(std::max(0.0, p2.squaredNorm() - v0 * v0)) * sin_theta;
  const Eigen::Vector3d r1 = (p1 + (p2 - v0 * p3) * (alpha / beta) * cos_theta - u0 * p3) / alpha;
  const Eigen::Vector3d r2 = sin_theta / beta * (p2 - v0 * p3);
  const Eigen::Vector3d r3 = p3;
  // Eq. 10.
  const double tx = (p14 + (p24 - v0 * p34) * (alpha / beta) * cos_theta - u0 * p34) / alpha;
  const double ty = sin_theta / beta * (p24 - v0 * p34);
  const double tz = p34;

  CameraDecomposition decomposition;
  decomposition.theta = theta;
  decomposition.camera_matrix << alpha, -alpha * cos_theta / sin_theta, u0, 0.0, beta / sin_theta, v0, 0.0, 0.0, 1.0;
  decomposition.rotation.row(0) = r1.transpose();
  decomposition.rotation.row(1) = r2.transpose();
  decomposition.rotation.row(2) = r3.transpose();
  decomposition.translation = {tx, ty, tz};
  return decomposition;
}

Result<DltCalibration> calibrateDlt(const std::vector<Eigen::Vector3d>& world_points,
                                    const std::vector<Eigen::Vector2d>& pixels) {
  const size_t count = world_points.size();
  if (count != pixels.size()) {
    return Status::error(
        detail::concat("DLT: ", count, " world points but ", pixels.size(), " pixels; they must pair up"));
  }
  if (count < 6) {
    return Status::error(
        detail::concat("DLT: ", count, " points, at least 6 are needed (11 unknowns, 2 equations each)"));
  }
  for (size_t i = 0; i < count; ++i) {
    if (!world_points[i].allFinite()) return Status::error(detail::concat("DLT: world point ", i, " is not finite"));
    if (!pixels[i].allFinite()) return Status::error(detail::concat("DLT: pixel ", i, " is not finite"));
  }

  // Shape of the target: singular values of the centred world points.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& point : world_points) centroid += point;
  centroid /= static_cast<double>(count);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& point : world_points) scatter += (point - centroid) * (point - centroid).transpose();
  const Eigen::Vector3d spread = Eigen::JacobiSVD<Eigen::Matrix3d>(scatter).singularValues().cwiseSqrt();
  if (!(spread[0] > 0)) return Status::error("DLT: all world points coincide");
  if (spread[1] < kDltMinThicknessRatio * spread[0]) {
    return Status::error(detail::concat("DLT: the world points are collinear (singular value ratio ",
                                        spread[1] / spread[0], " < ", kDltMinThicknessRatio, ")"));
  }
  if (spread[2] < kDltMinThicknessRatio * spread[0]) {
    return Status::error(detail::concat("DLT: the world points are coplanar (singular value ratio ",
                                        spread[2] / spread[0], " < ", kDltMinThicknessRatio,
                                        "); a planar target does not determine P, use a 3D target"));
  }

  const Eigen::Matrix4d world_normaliser = normalisingTransform<3>(world_points);
  const Eigen::Matrix3d pixel_normaliser = normalisingTransform<2>(pixels);
  if (pixel_normaliser(2, 2) == 0) return Status::error("DLT: all pixels coincide");

  // Eqs. 3-7 on normalised points, p = [p1^T p14 p2^T p24 p3^T p34]^T:
  //   [X~^T, 0, -x X~^T] p = 0,   [0, X~^T, -y X~^T] p = 0.
  Eigen::Matrix<double, Eigen::Dynamic, 12> equations(2 * count, 12);
  for (size_t i = 0; i < count; ++i) {
    const Eigen::Vector4d world = world_normaliser * world_points[i].homogeneous();
    const Eigen::Vector2d pixel = (pixel_normaliser * pixels[i].homogeneous()).head<2>();
    const auto row = static_cast<Eigen::Index>(2 * i);
    equations.row(row) << world.transpose(), Eigen::RowVector4d::Zero(), -pixel.x() * world.transpose();
    equations.row(row + 1) << Eigen::RowVector4d::Zero(), world.transpose(), -pixel.y() * world.transpose();
  }
  // The right singular vector of the smallest singular value is the eigenvector of E^T E
  // of the smallest eigenvalue (the seed's wording), without squaring E's condition.
  const Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 12>> svd(equations, Eigen::ComputeFullV);
  const auto& singular = svd.singularValues();
  if (!(singular[10] > 1e-9 * singular[0])) {
    return Status::error(detail::concat(
        "DLT: degenerate configuration, the projection is not unique (singular value "
        "ratio ",
        singular[10] / singular[0], "): too few distinct points, or points and camera on a twisted cubic"));
  }
  const Eigen::Matrix<double, 12, 1> solution = svd.matrixV().col(11);
  ProjectionMatrix normalised_projection;
  normalised_projection.row(0) = solution.segment<4>(0).transpose();
  normalised_projection.row(1) = solution.segment<4>(4).transpose();
  normalised_projection.row(2) = solution.segment<4>(8).transpose();
  ProjectionMatrix projection = pixel_normaliser.inverse() * normalised_projection * world_normaliser;

  auto decomposition = decomposeProjection(projection);
  if (!decomposition) return Status::error("DLT: " + decomposition.message());
  // The same scale and sign as decomposeProjection(): |p3| = 1, det M > 0.
  projection /= (projection.leftCols<3>().determinant() > 0 ? 1.0 : -1.0) * projection.block<1, 3>(2, 0).norm();

  DltCalibration calibration;
  calibration.projection = projection;
  calibration.camera_matrix = decomposition->camera_matrix;
  calibration.rotation = decomposition->rotation;
  calibration.translation = decomposition->translation;
  calibration.per_point_error_px.reserve(count);
  double squared_sum = 0.0;
  for (size_t i = 0; i < count; ++i) {
    const Eigen::Vector3d h = projection * world_points[i].homogeneous();
    // With |p3| = 1 and det M > 0, h_3 is the point's depth in the camera frame.
    if (!(h.z() > 0)) {
      return Status::error(detail::concat("DLT: world point ", i, " is behind the calibrated camera (depth ", h.z(),
                                          " mm): check the correspondences and the handedness of the target frame"));
    }
    const double error = (h.hnormalized() - pixels[i]).norm();
    calibration.per_point_error_px.push_back(error);
    squared_sum += error * error;
  }
  calibration.rms_reprojection_px = std::sqrt(squared_sum / static_cast<double>(count));
  return calibration;
}

}  // namespace seampilot
