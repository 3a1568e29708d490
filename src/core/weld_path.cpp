#include "seampilot/core/weld_path.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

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

// The through point's distance from the line through start and end, over their distance.
double arcBulge(const Eigen::Vector3d& start, const Eigen::Vector3d& through, const Eigen::Vector3d& end) {
  const Eigen::Vector3d chord = end - start;
  return (through - start).cross(chord).norm() / chord.squaredNorm();
}

// Orients a path point and maps it to the path's frame, as PathOptions says.
class PointPlacer {
 public:
  explicit PointPlacer(const PathOptions& options)
      : world_from_camera_(options.world_from_flange
                               ? Isometry3(*options.world_from_flange * *options.flange_from_camera)
                               : Isometry3::Identity()),
        camera_approach_(
            options.approach == ApproachMode::kWorldDirection
                ? Eigen::Vector3d(world_from_camera_.linear().transpose() * options.world_approach.normalized())
                : Eigen::Vector3d::UnitZ()),
        torch_angles_((Eigen::AngleAxisd(degToRad(options.work_angle_deg), Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(degToRad(options.travel_angle_deg), Eigen::Vector3d::UnitY()))
                          .toRotationMatrix()) {}

  // Sets the point's position, rotation and angles from its camera-frame position and tangent.
  void place(const Eigen::Vector3d& camera_position, Eigen::Vector3d tangent, PathPoint& point) const {
    if (tangent.norm() < 1e-9) tangent = Eigen::Vector3d::UnitX();
    tangent.normalize();
    Eigen::Vector3d z_axis = camera_approach_ - camera_approach_.dot(tangent) * tangent;
    if (z_axis.norm() < 1e-6) {  // tangent along the approach: any perpendicular will do
      z_axis = tangent.unitOrthogonal();
    }
    z_axis.normalize();
    Eigen::Matrix3d camera_from_point_rotation;
    camera_from_point_rotation.col(0) = tangent;
    camera_from_point_rotation.col(1) = z_axis.cross(tangent);
    camera_from_point_rotation.col(2) = z_axis;
    camera_from_point_rotation = camera_from_point_rotation * torch_angles_;

    Isometry3 camera_from_point = Isometry3::Identity();
    camera_from_point.linear() = camera_from_point_rotation;
    camera_from_point.translation() = camera_position;
    const Isometry3 frame_from_point = world_from_camera_ * camera_from_point;
    point.position = frame_from_point.translation();
    point.rotation = frame_from_point.linear();
    point.angles = seedEulerFromRotation(point.rotation);
  }

 private:
  Isometry3 world_from_camera_;
  Eigen::Vector3d camera_approach_;
  Eigen::Matrix3d torch_angles_;
};

// A pixel track through three matched pixels (reference or other view) for the points between
// them: on the image circle through the three (the arc the operator drew), at the same share
// of each half (start to through, through to end) as the 3D point; straight when the three
// pixels are collinear. Perspective bends the image of a 3D circle, so between the matched
// pixels this is an approximation for display and files; the 3D points do not use it.
class ArcPixels {
 public:
  explicit ArcPixels(const std::array<cv::Point2d, 3>& pixels) : pixels_(pixels) {
    auto lift = [](const cv::Point2d& p) { return Eigen::Vector3d(p.x, p.y, 0); };
    auto circle = circularArcThrough(lift(pixels[0]), lift(pixels[1]), lift(pixels[2]));
    if (circle) circle_ = *circle;
  }
  // Half 0 (start to through) or 1 (through to end), share in [0, 1] of that half.
  cv::Point2d at(int half, double share) const {
    const cv::Point2d& a = pixels_[half];
    const cv::Point2d& b = pixels_[half + 1];
    if (!circle_) return a + share * (b - a);
    const double from = half == 0 ? 0.0 : circle_->through_angle;
    const double to = half == 0 ? circle_->through_angle : circle_->sweep;
    const Eigen::Vector3d p = circle_->pointAt(from + share * (to - from));
    return {p.x(), p.y()};
  }

 private:
  std::array<cv::Point2d, 3> pixels_;
  std::optional<CircularArc3> circle_;
};

Result<SeamPath> computeArcPath(const SeamCorrespondence& correspondence, const MatchGeometry& geometry,
                                const PathOptions& options, SeamPath path) {
  if (correspondence.polylines.size() != 1 || correspondence.polylines[0].size() != 3) {
    size_t count = 0;
    for (const auto& polyline : correspondence.polylines) count += polyline.size();
    return Status::error(detail::concat("a drawn arc needs one polyline of three points (start, through, end); got ",
                                        correspondence.polylines.size(), " polyline(s) of ", count, " point(s)"));
  }
  static const char* const kNames[] = {"start", "through", "end"};
  const auto& matched = correspondence.polylines[0];
  std::array<DensePoint, 3> ends;  // start, through, end
  for (size_t k = 0; k < 3; ++k) {
    auto triangulated = geometry.triangulate(correspondence.reference_role, matched[k].reference, matched[k].other);
    if (!triangulated) {
      return Status::error(
          detail::concat("the arc's ", kNames[k], " point cannot be triangulated: ", triangulated.message()));
    }
    DensePoint& d = ends[k];
    d.position = triangulated->camera_point;
    d.residual_px = std::hypot(triangulated->reprojection_px, matched[k].fit_residual_px / (2 * std::sqrt(2.0)));
    d.sigma_mm = geometry.depthSigma(correspondence.reference_role, matched[k].reference, matched[k].other,
                                     matched[k].sigma_offset_px);
    d.reference = matched[k].reference;
    d.other = matched[k].other;
    path.dense_camera_points.push_back(d.position);
  }
  auto arc = circularArcThrough(ends[0].position, ends[1].position, ends[2].position);
  if (!arc) {
    const Eigen::Vector3d chord = ends[2].position - ends[0].position;
    const double share =
        chord.squaredNorm() > 0 ? (ends[1].position - ends[0].position).dot(chord) / chord.squaredNorm() : -1.0;
    if (chord.norm() >= 1.0 && share > 0 && share < 1 &&
        arcBulge(ends[0].position, ends[1].position, ends[2].position) < kMinArcBulge) {
      // Straight within the bulge: the path through the three points.
      SeamCorrespondence straight = correspondence;
      straight.shape = SeamCorrespondence::Shape::kPolylines;
      return computeSeamPath(straight, geometry, options, path.frame);
    }
    std::string why = arc.message();
    if (share <= 0 || share >= 1) why += "; the through point is not between the start and the end";
    return Status::error("the drawn arc's points in 3D: " + why);
  }
  path.length_mm = arc->length();
  if (path.length_mm < 1.0) return Status::error(detail::concat("the seam is only ", path.length_mm, " mm long in 3D"));

  const ArcPixels reference_pixels({ends[0].reference, ends[1].reference, ends[2].reference});
  const ArcPixels other_pixels({ends[0].other, ends[1].other, ends[2].other});
  const PointPlacer placer(options);
  const int n = options.points;
  path.points.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    // Equal arc lengths are equal angles on a circle.
    const double angle = arc->sweep * k / (n - 1);
    const int half = angle <= arc->through_angle ? 0 : 1;
    const double from = half == 0 ? 0.0 : arc->through_angle;
    const double to = half == 0 ? arc->through_angle : arc->sweep;
    const double share = std::clamp((angle - from) / (to - from), 0.0, 1.0);
    const DensePoint& a = ends[half];
    const DensePoint& b = ends[half + 1];
    PathPoint point;
    placer.place(arc->pointAt(angle), arc->tangentAt(angle), point);
    point.residual_px = a.residual_px + share * (b.residual_px - a.residual_px);
    point.sigma_mm = a.sigma_mm + share * (b.sigma_mm - a.sigma_mm);
    point.reference_pixel = reference_pixels.at(half, share);
    point.other_pixel = other_pixels.at(half, share);
    path.points.push_back(point);
  }
  return path;
}

}  // namespace

Eigen::Vector3d CircularArc3::pointAt(double angle) const {
  return centre + radius * (std::cos(angle) * u_axis + std::sin(angle) * v_axis);
}

Eigen::Vector3d CircularArc3::tangentAt(double angle) const {
  return -std::sin(angle) * u_axis + std::cos(angle) * v_axis;
}

Result<CircularArc3> circularArcThrough(const Eigen::Vector3d& start, const Eigen::Vector3d& through,
                                        const Eigen::Vector3d& end) {
  if (!start.allFinite() || !through.allFinite() || !end.allFinite())
    return Status::error("the arc's points must be finite");
  const std::array<std::pair<const char*, const Eigen::Vector3d*>, 3> points = {
      {{"start", &start}, {"through", &through}, {"end", &end}}};
  for (size_t a = 0; a < 3; ++a) {
    for (size_t b = a + 1; b < 3; ++b) {
      const double distance = (*points[a].second - *points[b].second).norm();
      if (distance < 1e-9) {
        return Status::error(detail::concat("the arc's ", points[a].first, " and ", points[b].first,
                                            " points coincide (", distance, " mm apart)"));
      }
    }
  }
  const double bulge = arcBulge(start, through, end);
  if (bulge < kMinArcBulge) {
    return Status::error(detail::concat("the arc's points are collinear (the through point is ", bulge,
                                        " of the start-end distance off their line, below ", kMinArcBulge, ")"));
  }
  // Circumcentre: end + ((|a|^2 b - |b|^2 a) x (a x b)) / (2 |a x b|^2), a and b from the end.
  const Eigen::Vector3d a = start - end, b = through - end;
  const Eigen::Vector3d normal_scaled = a.cross(b);
  CircularArc3 arc;
  arc.centre =
      end + (a.squaredNorm() * b - b.squaredNorm() * a).cross(normal_scaled) / (2 * normal_scaled.squaredNorm());
  arc.radius = (start - arc.centre).norm();
  arc.u_axis = (start - arc.centre) / arc.radius;
  // Points on a circle go round the triangle's normal in their order along the arc, so angles
  // about this normal increase from start through `through` to the end.
  const Eigen::Vector3d normal = (through - start).cross(end - through).normalized();
  arc.v_axis = normal.cross(arc.u_axis).normalized();
  auto angleOf = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d r = p - arc.centre;
    const double angle = std::atan2(r.dot(arc.v_axis), r.dot(arc.u_axis));
    return angle < 0 ? angle + 2 * std::numbers::pi : angle;
  };
  arc.through_angle = angleOf(through);
  arc.sweep = angleOf(end);
  return arc;
}

Result<SeamPath> computeSeamPath(const SeamCorrespondence& correspondence, const MatchGeometry& geometry,
                                 const PathOptions& options, const std::string& camera_frame_name) {
  if (Status status = options.validate(); !status) return status;
  SeamPath path;
  path.frame = options.world_from_flange ? "world" : camera_frame_name;
  if (correspondence.shape == SeamCorrespondence::Shape::kArc)
    return computeArcPath(correspondence, geometry, options, std::move(path));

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

  const PointPlacer placer(options);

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
    PathPoint point;
    placer.place(at.position, ahead_point.position - behind_point.position, point);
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
