#include "seampilot/core/psvs.h"

#include <cmath>

namespace seampilot {

Status PsvsParameters::validate() const {
  auto bad = [](const char* name, double value, const char* rule) {
    return Status::error(detail::concat(name, " = ", value, ": ", rule));
  };
  if (image_width <= 0) return bad("image_width", image_width, "must be > 0");
  if (image_height <= 0) return bad("image_height", image_height, "must be > 0");
  if (!std::isfinite(a_u) || a_u <= 0) return bad("a_u", a_u, "must be finite and > 0");
  if (!std::isfinite(a_v) || a_v <= 0) return bad("a_v", a_v, "must be finite and > 0");
  if (!std::isfinite(u_l0)) return bad("u_l0", u_l0, "must be finite");
  if (!std::isfinite(u_r0)) return bad("u_r0", u_r0, "must be finite");
  if (!std::isfinite(v_0)) return bad("v_0", v_0, "must be finite");
  if (!std::isfinite(b) || b <= 0) return bad("b", b, "must be finite and > 0");
  if (!std::isfinite(l)) return bad("l", l, "must be finite");
  if (!std::isfinite(m)) return bad("m", m, "must be finite");
  if (b + m <= 0) return bad("m", m, "b + m must be > 0 (the left virtual camera must stay left of the right one)");
  return Status::ok();
}

PsvsModel::PsvsModel(const PsvsParameters& parameters) : parameters_(parameters) {
  const Status status = parameters.validate();
  SP_CHECK(status.isOk(), "invalid PSVS parameters: ", status.message());
}

Eigen::Vector3d PsvsModel::cameraFromSeed(const Eigen::Vector3d& seed_point) {
  return {seed_point.x(), -seed_point.y(), seed_point.z()};
}

Eigen::Vector3d PsvsModel::seedFromCamera(const Eigen::Vector3d& camera_point) {
  return {camera_point.x(), -camera_point.y(), camera_point.z()};
}

Eigen::Vector3d PsvsModel::leftCentre() const {
  const auto& p = parameters_;
  return {-p.b / 2 - p.m, 0.0, p.l - p.b / 2};
}

Eigen::Vector3d PsvsModel::rightCentre() const {
  const auto& p = parameters_;
  return {p.b / 2, 0.0, -p.b / 2};
}

namespace {
Eigen::Matrix<double, 3, 4> projectionAt(double a_u, double a_v, double u0, double v0, const Eigen::Vector3d& centre) {
  Eigen::Matrix3d k;
  k << a_u, 0, u0, 0, a_v, v0, 0, 0, 1;
  Eigen::Matrix<double, 3, 4> extrinsic;
  extrinsic << Eigen::Matrix3d::Identity(), -centre;
  return k * extrinsic;
}
}  // namespace

Eigen::Matrix<double, 3, 4> PsvsModel::leftProjection() const {
  const auto& p = parameters_;
  return projectionAt(p.a_u, p.a_v, p.u_l0, p.v_0, leftCentre());
}

Eigen::Matrix<double, 3, 4> PsvsModel::rightProjection() const {
  const auto& p = parameters_;
  return projectionAt(p.a_u, p.a_v, p.u_r0, p.v_0, rightCentre());
}

std::optional<PsvsPixelPair> PsvsModel::project(const Eigen::Vector3d& camera_point) const {
  const auto& p = parameters_;
  const Eigen::Vector3d in_left = camera_point - leftCentre();
  const Eigen::Vector3d in_right = camera_point - rightCentre();
  if (!(in_left.z() > 0) || !(in_right.z() > 0)) return std::nullopt;
  PsvsPixelPair pixels;
  pixels.left = {p.u_l0 + p.a_u * in_left.x() / in_left.z(), p.v_0 + p.a_v * in_left.y() / in_left.z()};
  pixels.right = {p.u_r0 + p.a_u * in_right.x() / in_right.z(), p.v_0 + p.a_v * in_right.y() / in_right.z()};
  return pixels;
}

double PsvsModel::disparity(const PsvsPixelPair& pixels) const {
  return (pixels.left.x() - parameters_.u_l0) - (pixels.right.x() - parameters_.u_r0);
}

Result<Eigen::Vector3d> PsvsModel::triangulateSeed(const PsvsPixelPair& pixels) const {
  const auto& p = parameters_;
  const double left_offset = pixels.left.x() - p.u_l0;
  const double right_offset = pixels.right.x() - p.u_r0;
  const double denominator = left_offset - right_offset;
  if (!(denominator > 0)) {
    return Status::error(detail::concat("PSVS disparity ", denominator,
                                        " px is not positive: the point is at infinity or behind the camera"));
  }
  const double z = (p.b * p.a_u + left_offset * p.l + p.a_u * p.m) / denominator - p.b / 2;  // eq. 9
  const double depth_right = z + p.b / 2;
  if (!(depth_right > 0) || !(depth_right - p.l > 0)) {
    return Status::error(detail::concat("PSVS point at z = ", z, " mm is behind a virtual camera"));
  }
  const double x = right_offset / p.a_u * depth_right + p.b / 2;       // eq. 7
  const double y = -(pixels.right.y() - p.v_0) / p.a_v * depth_right;  // eq. 8
  return Eigen::Vector3d(x, y, z);
}

Result<Eigen::Vector3d> PsvsModel::triangulate(const PsvsPixelPair& pixels) const {
  auto seed_point = triangulateSeed(pixels);
  if (!seed_point) return seed_point.status();
  return cameraFromSeed(*seed_point);
}

double PsvsModel::depthSigma(const PsvsPixelPair& pixels, double sigma_disparity_px) const {
  const auto& p = parameters_;
  const double left_offset = pixels.left.x() - p.u_l0;
  const double d = disparity(pixels);
  // Z + b/2 = N / d with N = b a_u + left_offset l + a_u m; dZ/dd = -N / d^2.
  const double numerator = p.b * p.a_u + left_offset * p.l + p.a_u * p.m;
  return std::abs(numerator / (d * d)) * sigma_disparity_px;
}

}  // namespace seampilot
