#include "seampilot/core/weld_path.h"

#include <Eigen/Geometry>
#include <cmath>

namespace seampilot {

Status PathOptions::validate() const {
  if (points < 3 || points > 1000) return Status::error(detail::concat("points = ", points, ": must be in 3..1000"));
  if (flange_from_camera.has_value() != world_from_flange.has_value()) {
    return Status::error("the hand-eye (F_T_C) and the flange pose (W_T_F) go together: give both or neither");
  }
  if (approach == ApproachMode::kWorldDirection && !world_from_flange) {
    return Status::error("a world approach direction needs the hand-eye and flange poses");
  }
  if (!world_approach.allFinite() || world_approach.norm() < 1e-9)
    return Status::error("world approach direction is zero");
  if (!std::isfinite(work_angle_deg) || std::abs(work_angle_deg) >= 90) {
    return Status::error(detail::concat("work angle = ", work_angle_deg, " deg: must be within (-90, 90)"));
  }
  if (!std::isfinite(travel_angle_deg) || std::abs(travel_angle_deg) >= 90) {
    return Status::error(detail::concat("travel angle = ", travel_angle_deg, " deg: must be within (-90, 90)"));
  }
  if (!(tangent_half_length_mm > 0)) return Status::error("tangent half length must be > 0");
  return Status::ok();
}

namespace {

struct DensePoint {
  Eigen::Vector3d position;
  double arc = 0;  // cumulative 3D arc length over all polylines
  double residual_px = 0;
  double sigma_mm = 0;
  cv::Point2d reference, other;
  int polyline = 0;
  bool interpolated = false;
};

// Position and attributes at arc length s within one polyline's dense points [first, last].
DensePoint interpolate(const std::vector<DensePoint>& dense, size_t first, size_t last, double s) {
  size_t lo = first, hi = last;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (dense[mid].arc <= s ? lo : hi) = mid;
  }
  const DensePoint& a = dense[lo];
  const DensePoint& b = dense[hi];
  const double span = b.arc - a.arc;
  const double t = span > 0 ? std::clamp((s - a.arc) / span, 0.0, 1.0) : 0.0;
  DensePoint p = t < 0.5 ? a : b;
  p.position = a.position + t * (b.position - a.position);
  p.reference = a.reference + t * (b.reference - a.reference);
  p.other = a.other + t * (b.other - a.other);
  p.residual_px = a.residual_px + t * (b.residual_px - a.residual_px);
  p.sigma_mm = a.sigma_mm + t * (b.sigma_mm - a.sigma_mm);
  p.arc = s;
  return p;
}

}  // namespace

Result<SeamPath> computeSeamPath(const SeamCorrespondence& correspondence, const MatchGeometry& geometry,
                                 const PathOptions& options, const std::string& camera_frame_name) {
  if (Status status = options.validate(); !status) return status;
  SeamPath path;
  path.frame = options.world_from_flange ? "world" : camera_frame_name;

  // 1. Triangulate every matched point, polyline by polyline (closed ones repeat their start).
  std::vector<DensePoint> dense;
  std::vector<std::pair<size_t, size_t>> spans;  // [first, last] per polyline in `dense`
  int behind = 0;
  for (size_t polyline = 0; polyline < correspondence.polylines.size(); ++polyline) {
    const auto& matched = correspondence.polylines[polyline];
    const size_t first = dense.size();
    for (const MatchedPoint& point : matched) {
      auto triangulated = geometry.triangulate(correspondence.reference_role, point.reference, point.other);
      if (!triangulated) {
        ++behind;
        continue;
      }
      DensePoint d;
      d.position = triangulated->camera_point;
      // The measured pair differs from the fitted one by fit_residual_px in the other view;
      // shared by both views that is an RMS over the four coordinates of r / (2 sqrt 2).
      d.residual_px = std::hypot(triangulated->reprojection_px, point.fit_residual_px / (2 * std::sqrt(2.0)));
      d.sigma_mm =
          geometry.depthSigma(correspondence.reference_role, point.reference, point.other, point.sigma_offset_px);
      d.reference = point.reference;
      d.other = point.other;
      d.polyline = static_cast<int>(polyline);
      d.interpolated = point.interpolated;
      dense.push_back(d);
      path.dense_camera_points.push_back(d.position);
    }
    if (dense.size() == first) continue;
    // A closed seam: the path returns to its start.
    const bool closed = matched.size() > 2 && cv::norm(matched.front().reference - matched.back().reference) <= 1.5 &&
                        dense.size() - first > 2;
    if (closed) {
      DensePoint back = dense[first];
      dense.push_back(back);
    }
    spans.emplace_back(first, dense.size() - 1);
  }
  if (dense.empty()) {
    return Status::error(
        detail::concat("no point of the seam could be triangulated (", behind, " behind the camera or at infinity)"));
  }
  double arc = 0;
  for (const auto& [first, last] : spans) {
    dense[first].arc = arc;
    for (size_t i = first + 1; i <= last; ++i) {
      arc += (dense[i].position - dense[i - 1].position).norm();
      dense[i].arc = arc;
    }
  }
  path.length_mm = arc;
  if (arc < 1.0) return Status::error(detail::concat("the seam is only ", arc, " mm long in 3D"));

  // Output frame.
  const Isometry3 world_from_camera = options.world_from_flange
                                          ? Isometry3(*options.world_from_flange * *options.flange_from_camera)
                                          : Isometry3::Identity();
  const Eigen::Vector3d camera_approach =
      options.approach == ApproachMode::kWorldDirection
          ? Eigen::Vector3d(world_from_camera.linear().transpose() * options.world_approach.normalized())
          : Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d torch_angles = (Eigen::AngleAxisd(degToRad(options.work_angle_deg), Eigen::Vector3d::UnitX()) *
                                        Eigen::AngleAxisd(degToRad(options.travel_angle_deg), Eigen::Vector3d::UnitY()))
                                           .toRotationMatrix();

  // 2. N points equally spaced by arc length (span boundaries share their arc value).
  const int n = options.points;
  path.points.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double s = arc * k / (n - 1);
    size_t span_index = 0;
    while (span_index + 1 < spans.size() && dense[spans[span_index].second].arc < s) ++span_index;
    const auto [first, last] = spans[span_index];
    const DensePoint at = first == last
                              ? dense[first]
                              : interpolate(dense, first, last, std::clamp(s, dense[first].arc, dense[last].arc));
    // Tangent from the points tangent_half_length_mm before and after, within the span.
    const double h = options.tangent_half_length_mm;
    const DensePoint behind_point =
        first == last ? at : interpolate(dense, first, last, std::max(dense[first].arc, at.arc - h));
    const DensePoint ahead_point =
        first == last ? at : interpolate(dense, first, last, std::min(dense[last].arc, at.arc + h));
    Eigen::Vector3d tangent = ahead_point.position - behind_point.position;
    if (tangent.norm() < 1e-9) tangent = Eigen::Vector3d::UnitX();
    tangent.normalize();
    Eigen::Vector3d z_axis = camera_approach - camera_approach.dot(tangent) * tangent;
    if (z_axis.norm() < 1e-6) {  // tangent along the approach: any perpendicular will do
      z_axis = tangent.unitOrthogonal();
    }
    z_axis.normalize();
    Eigen::Matrix3d camera_from_point_rotation;
    camera_from_point_rotation.col(0) = tangent;
    camera_from_point_rotation.col(1) = z_axis.cross(tangent);
    camera_from_point_rotation.col(2) = z_axis;
    camera_from_point_rotation = camera_from_point_rotation * torch_angles;

    Isometry3 camera_from_point = Isometry3::Identity();
    camera_from_point.linear() = camera_from_point_rotation;
    camera_from_point.translation() = at.position;
    const Isometry3 frame_from_point = world_from_camera * camera_from_point;

    PathPoint point;
    point.position = frame_from_point.translation();
    point.rotation = frame_from_point.linear();
    point.angles = seedEulerFromRotation(point.rotation);
    point.residual_px = at.residual_px;
    point.sigma_mm = at.sigma_mm;
    point.reference_pixel = at.reference;
    point.other_pixel = at.other;
    point.polyline = at.polyline;
    point.interpolated = at.interpolated;
    path.points.push_back(point);
  }
  return path;
}

}  // namespace seampilot
