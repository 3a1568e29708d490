#include "seampilot/core/scene_synth.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <utility>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/yaml_io.h"

namespace seampilot {

// ---------------------------------------------------------------------------------------
// Names

std::string toString(SeamStyle style) {
  return style == SeamStyle::kDarkLine ? "line" : "step";
}

Result<SeamStyle> seamStyleFromString(const std::string& name) {
  if (name == "line") return SeamStyle::kDarkLine;
  if (name == "step") return SeamStyle::kStepEdge;
  return Status::error("unknown seam style '" + name + "' (expected line or step)");
}

std::string toString(SeamShape shape) {
  switch (shape) {
    case SeamShape::kStraight:
      return "straight";
    case SeamShape::kArc:
      return "arc";
    case SeamShape::kPolyline:
      return "polyline";
    case SeamShape::kSquare:
      return "square";
    case SeamShape::kTJunction:
      return "tjunction";
    case SeamShape::kWeld:
      return "weld";
  }
  return "?";
}

Result<SeamShape> seamShapeFromString(const std::string& name) {
  for (SeamShape shape : {SeamShape::kStraight, SeamShape::kArc, SeamShape::kPolyline, SeamShape::kSquare,
                          SeamShape::kTJunction, SeamShape::kWeld}) {
    if (toString(shape) == name) return shape;
  }
  return Status::error("unknown seam shape '" + name +
                       "' (expected straight, arc, polyline, square, tjunction or weld)");
}

std::string toString(SynthRig rig) {
  return rig == SynthRig::kPsvs ? "psvs" : "stereo";
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool insideRect(const Eigen::Vector2d& p, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  return p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y();
}
bool strictlyInsideRect(const Eigen::Vector2d& p, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  return p.x() > lo.x() && p.x() < hi.x() && p.y() > lo.y() && p.y() < hi.y();
}

bool validColour(const std::string& colour) {
  if (colour.size() != 7 || colour[0] != '#') return false;
  return std::all_of(colour.begin() + 1, colour.end(),
                     [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
}

// Liang-Barsky: the part [t0, t1] of a + t (b - a), t in [0, 1], inside the rectangle.
bool clipSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& lo,
                 const Eigen::Vector2d& hi, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int axis = 0; axis < 2; ++axis) {
    const double p[2] = {-d[axis], d[axis]};
    const double q[2] = {a[axis] - lo[axis], hi[axis] - a[axis]};
    for (int k = 0; k < 2; ++k) {
      if (p[k] == 0.0) {
        if (q[k] < 0.0) return false;
      } else {
        const double r = q[k] / p[k];
        if (p[k] < 0.0) {
          t0 = std::max(t0, r);
        } else {
          t1 = std::min(t1, r);
        }
      }
    }
  }
  return t0 <= t1;
}

// The pieces of an open polyline inside a rectangle.
std::vector<std::vector<Eigen::Vector2d>> clipPolyline(const std::vector<Eigen::Vector2d>& points,
                                                       const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  std::vector<std::vector<Eigen::Vector2d>> pieces;
  bool open_piece = false;
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    double t0 = 0, t1 = 0;
    if (!clipSegment(points[i], points[i + 1], lo, hi, t0, t1)) {
      open_piece = false;
      continue;
    }
    const Eigen::Vector2d start = points[i] + t0 * (points[i + 1] - points[i]);
    const Eigen::Vector2d end = points[i] + t1 * (points[i + 1] - points[i]);
    if (!open_piece || t0 > 0.0) {
      pieces.push_back({start});
    }
    if ((end - pieces.back().back()).norm() > 0.0) pieces.back().push_back(end);
    open_piece = t1 >= 1.0;
  }
  pieces.erase(std::remove_if(pieces.begin(), pieces.end(), [](const auto& piece) { return piece.size() < 2; }),
               pieces.end());
  return pieces;
}

bool segmentsIntersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& d) {
  const double d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a);
  const double d3 = cross2(d - c, a - c), d4 = cross2(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r, double side) {
    return side == 0.0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

// Segments of a polyline as (start, end) index pairs; closed adds the closing one.
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> segmentsOf(const std::vector<Eigen::Vector2d>& points,
                                                                    bool closed) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> segments;
  for (size_t i = 0; i + 1 < points.size(); ++i) segments.emplace_back(points[i], points[i + 1]);
  if (closed && points.size() >= 3) segments.emplace_back(points.back(), points.front());
  return segments;
}

bool selfIntersects(const std::vector<Eigen::Vector2d>& points, bool closed) {
  const auto segments = segmentsOf(points, closed);
  const size_t n = segments.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 2; j < n; ++j) {
      if (closed && i == 0 && j == n - 1) continue;  // neighbours through the closing vertex
      if (segmentsIntersect(segments[i].first, segments[i].second, segments[j].first, segments[j].second)) return true;
    }
  }
  return false;
}

std::string seamName(const SceneSeam& seam) {
  return detail::concat("seam ", seam.id);
}

// splitmix64: a tiny, portable generator, so that the texture of a seed is the same
// everywhere (std distributions are implementation-defined).
struct SplitMix {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
};

}  // namespace

// ---------------------------------------------------------------------------------------
// Validation

Status PlateTexture::validate() const {
  auto bad = [](const char* name, double value, const char* rule) {
    return Status::error(detail::concat("texture ", name, " = ", value, ": ", rule));
  };
  if (!std::isfinite(mean)) return bad("mean", mean, "must be finite");
  if (!std::isfinite(rms) || rms < 0) return bad("rms", rms, "must be finite and >= 0");
  if (!std::isfinite(min_wavelength_mm) || min_wavelength_mm <= 0) {
    return bad("min_wavelength_mm", min_wavelength_mm, "must be finite and > 0");
  }
  if (!std::isfinite(max_wavelength_mm) || max_wavelength_mm < min_wavelength_mm) {
    return bad("max_wavelength_mm", max_wavelength_mm, "must be finite and >= min_wavelength_mm");
  }
  if (components < 1 || components > 64) return bad("components", components, "must be in 1..64");
  return Status::ok();
}

Status Scene::validate() const {
  if (!isRotation(camera_from_plate.linear(), 1e-6))
    return Status::error("camera_from_plate: rotation is not orthonormal");
  if (!camera_from_plate.translation().allFinite())
    return Status::error("camera_from_plate: translation is not finite");
  if (!plate_min.allFinite() || !plate_max.allFinite() || !(plate_min.array() < plate_max.array()).all()) {
    return Status::error(detail::concat("plate rectangle (", plate_min.transpose(), ") .. (", plate_max.transpose(),
                                        ") must be finite with min < max"));
  }
  if (Status status = texture.validate(); !status) return status;
  if (!std::isfinite(background_intensity)) return Status::error("background_intensity must be finite");
  std::set<int> ids;
  for (const SceneSeam& seam : seams) {
    const std::string name = seamName(seam);
    if (!ids.insert(seam.id).second) return Status::error(name + ": id used twice");
    const size_t minimum = seam.closed ? 3 : 2;
    if (seam.points.size() < minimum) {
      return Status::error(detail::concat(name, ": points: ", seam.points.size(), " given, at least ", minimum,
                                          seam.closed ? " for a closed seam" : ""));
    }
    for (const auto& point : seam.points) {
      if (!point.allFinite()) return Status::error(name + ": points: a point is not finite");
    }
    const auto segments = segmentsOf(seam.points, seam.closed);
    for (size_t i = 0; i < segments.size(); ++i) {
      if ((segments[i].second - segments[i].first).norm() < 1e-6) {
        return Status::error(detail::concat(name, ": points: segment ", i, " has zero length"));
      }
    }
    for (size_t i = 0; i + 1 < segments.size() + (seam.closed ? 1 : 0); ++i) {
      const auto& first = segments[i];
      const auto& second = segments[(i + 1) % segments.size()];
      const Eigen::Vector2d d1 = (first.second - first.first).normalized();
      const Eigen::Vector2d d2 = (second.second - second.first).normalized();
      if (d1.dot(d2) < std::cos(179.0 * kPi / 180.0)) {
        return Status::error(detail::concat(name, ": points: the polyline turns back on itself at vertex ", i + 1));
      }
    }
    if (!validColour(seam.colour)) return Status::error(name + ": colour '" + seam.colour + "' is not #rrggbb");
    if (seam.style == SeamStyle::kDarkLine) {
      if (!std::isfinite(seam.width_mm) || seam.width_mm <= 0) {
        return Status::error(detail::concat(name, ": width_mm = ", seam.width_mm, ": must be finite and > 0"));
      }
      if (!std::isfinite(seam.line_intensity)) return Status::error(name + ": line_intensity must be finite");
      for (const auto& point : seam.points) {
        if (!insideRect(point, plate_min, plate_max)) {
          return Status::error(detail::concat(name, ": dark line point (", point.transpose(), ") is off the plate"));
        }
      }
    } else {
      if (!std::isfinite(seam.step_contrast) || seam.step_contrast == 0.0) {
        return Status::error(
            detail::concat(name, ": step_contrast = ", seam.step_contrast, ": must be finite and != 0"));
      }
      if (seam.closed) {
        for (const auto& point : seam.points) {
          if (!insideRect(point, plate_min, plate_max)) {
            return Status::error(
                detail::concat(name, ": closed step point (", point.transpose(), ") is off the plate"));
          }
        }
        if (selfIntersects(seam.points, true)) return Status::error(name + ": a step edge may not cross itself");
      } else {
        if (strictlyInsideRect(seam.points.front(), plate_min, plate_max) ||
            strictlyInsideRect(seam.points.back(), plate_min, plate_max)) {
          return Status::error(name +
                               ": an open step edge must cross the plate: both ends on or outside the plate rectangle");
        }
        const auto pieces = clipPolyline(seam.points, plate_min, plate_max);
        if (pieces.size() != 1) {
          return Status::error(detail::concat(name, ": an open step edge must cross the plate in one piece (",
                                              pieces.size(), " pieces inside the plate)"));
        }
        if (selfIntersects(pieces.front(), false)) return Status::error(name + ": a step edge may not cross itself");
      }
    }
  }
  return Status::ok();
}

Eigen::Vector3d Scene::cameraPoint(const Eigen::Vector2d& plate_point) const {
  return camera_from_plate * Eigen::Vector3d(plate_point.x(), plate_point.y(), 0.0);
}

std::vector<Eigen::Vector2d> visibleSeamPolyline(const Scene& scene, const SceneSeam& seam) {
  if (seam.style == SeamStyle::kDarkLine || seam.closed) return seam.points;
  auto pieces = clipPolyline(seam.points, scene.plate_min, scene.plate_max);
  SP_CHECK_EQ(pieces.size(), size_t{1}, "open step seam ", seam.id, " does not cross the plate in one piece");
  return pieces.front();
}

Status SceneParameters::validate() const {
  auto bad = [](const char* name, double value, const char* rule) {
    return Status::error(detail::concat(name, " = ", value, ": ", rule));
  };
  if (!std::isfinite(distance_mm) || distance_mm <= 0 || distance_mm > 5000) {
    return bad("distance_mm", distance_mm, "must be in (0, 5000]");
  }
  if (!std::isfinite(tilt_deg) || std::abs(tilt_deg) >= 80) return bad("tilt_deg", tilt_deg, "must be in (-80, 80)");
  if (!std::isfinite(tilt_axis_deg)) return bad("tilt_axis_deg", tilt_axis_deg, "must be finite");
  if (!std::isfinite(spin_deg)) return bad("spin_deg", spin_deg, "must be finite");
  if (!std::isfinite(line_width_mm) || line_width_mm <= 0) return bad("line_width_mm", line_width_mm, "must be > 0");
  if (!std::isfinite(line_intensity) || line_intensity < 0 || line_intensity > 255) {
    return bad("line_intensity", line_intensity, "must be in [0, 255]");
  }
  if (!std::isfinite(step_contrast) || step_contrast <= 0 || step_contrast > 255) {
    return bad("step_contrast", step_contrast, "must be in (0, 255]");
  }
  if (!std::isfinite(background_intensity) || background_intensity < 0 || background_intensity > 255) {
    return bad("background_intensity", background_intensity, "must be in [0, 255]");
  }
  if (Status status = texture.validate(); !status) return status;
  if (style == SeamStyle::kStepEdge && shape == SeamShape::kTJunction) {
    return Status::error(
        "style step is not available for shape tjunction: a step edge is one polyline that crosses the plate or "
        "is closed");
  }
  return Status::ok();
}

Status RenderOptions::validate() const {
  if (supersample < 1 || supersample > 16) {
    return Status::error(detail::concat("supersample = ", supersample, ": must be in 1..16"));
  }
  if (edge_refinement < 1 || edge_refinement > 8) {
    return Status::error(detail::concat("edge_refinement = ", edge_refinement, ": must be in 1..8"));
  }
  if (!std::isfinite(noise_sigma) || noise_sigma < 0) {
    return Status::error(detail::concat("noise_sigma = ", noise_sigma, ": must be finite and >= 0"));
  }
  return Status::ok();
}

Status SynthesisOptions::validate() const {
  if (Status status = scene.validate(); !status) return status;
  if (Status status = render.validate(); !status) return status;
  if (bit_depth != 8 && bit_depth != 16)
    return Status::error(detail::concat("bit_depth = ", bit_depth, ": must be 8 or 16"));
  if (rig == SynthRig::kPsvs) {
    PsvsParameters psvs = makeSyntheticPsvs(0.0, 0.0);
    psvs.l = l_mm;
    psvs.m = m_mm;
    if (Status status = psvs.validate(); !status) return status;
    if (std::abs(l_mm) > 20 || std::abs(m_mm) > 20) {
      return Status::error(detail::concat("l = ", l_mm, " mm, m = ", m_mm, " mm: each must be within +-20 mm"));
    }
  } else {
    if (l_mm != 0.0 || m_mm != 0.0) return Status::error("l and m apply only to a PSVS rig");
    if (!std::isfinite(toe_in_deg) || std::abs(toe_in_deg) > 10) {
      return Status::error(detail::concat("toe_in_deg = ", toe_in_deg, ": must be within +-10"));
    }
  }
  return Status::ok();
}

// ---------------------------------------------------------------------------------------
// Presets

namespace {

const char* const kPalette[] = {"#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4"};

std::vector<Eigen::Vector2d> arcPoints(const Eigen::Vector2d& centre, double radius, double from_rad, double to_rad) {
  // Vertices about 1 mm apart: the chord deviates from the circle by < 4 um, and the
  // polyline (not the circle) is the ground truth, so rendering and truth agree exactly.
  const int count = std::max(2, static_cast<int>(std::ceil(std::abs(to_rad - from_rad) * radius / 1.0)));
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i <= count; ++i) {
    const double angle = from_rad + (to_rad - from_rad) * i / count;
    points.emplace_back(centre.x() + radius * std::cos(angle), centre.y() + radius * std::sin(angle));
  }
  return points;
}

double degToRadLocal(double degrees) {
  return degrees * kPi / 180.0;
}

}  // namespace

Scene makePresetScene(const SceneParameters& parameters, const Isometry3& camera_from_reference) {
  const Status status = parameters.validate();
  SP_CHECK(status.isOk(), "invalid scene parameters: ", status.message());
  Scene scene;
  const Eigen::Vector3d tilt_axis(std::cos(degToRadLocal(parameters.tilt_axis_deg)),
                                  std::sin(degToRadLocal(parameters.tilt_axis_deg)), 0.0);
  Isometry3 reference_from_plate = Isometry3::Identity();
  reference_from_plate.translation() = Eigen::Vector3d(0.0, 0.0, parameters.distance_mm);
  reference_from_plate.linear() = (Eigen::AngleAxisd(degToRadLocal(parameters.tilt_deg), tilt_axis) *
                                   Eigen::AngleAxisd(degToRadLocal(parameters.spin_deg), Eigen::Vector3d::UnitZ()))
                                      .toRotationMatrix();
  scene.camera_from_plate = camera_from_reference * reference_from_plate;
  scene.texture = parameters.texture;
  scene.background_intensity = parameters.background_intensity;
  const bool step = parameters.style == SeamStyle::kStepEdge;

  auto addSeam = [&](std::vector<Eigen::Vector2d> points, bool closed, double contrast_sign = 1.0) {
    SceneSeam seam;
    seam.id = static_cast<int>(scene.seams.size()) + 1;
    seam.style = parameters.style;
    seam.points = std::move(points);
    seam.closed = closed;
    seam.width_mm = parameters.line_width_mm;
    seam.line_intensity = parameters.line_intensity;
    seam.step_contrast = contrast_sign * parameters.step_contrast;
    seam.colour = kPalette[scene.seams.size() % std::size(kPalette)];
    scene.seams.push_back(std::move(seam));
  };
  using V = Eigen::Vector2d;
  // Line scenes: a plate larger than the view. Step scenes: a plate the open seams cross
  // from edge to edge (t = +-30 mm), on the darker background.
  scene.plate_min = V(-150, -120);
  scene.plate_max = V(150, 120);
  if (step) {
    scene.plate_min = V(-45, -30);
    scene.plate_max = V(45, 30);
  }
  switch (parameters.shape) {
    case SeamShape::kStraight:
      addSeam({V(0, -35), V(0, 35)}, false);
      break;
    case SeamShape::kArc:
      addSeam(arcPoints(V(-25, 0), 35.0, degToRadLocal(-60), degToRadLocal(60)), false);
      break;
    case SeamShape::kPolyline:
      addSeam({V(-15, -35), V(10, -15), V(-10, 5), V(15, 20), V(5, 35)}, false);
      break;
    case SeamShape::kSquare:
      addSeam({V(-15, -15), V(15, -15), V(15, 15), V(-15, 15)}, true);
      if (step) {
        scene.plate_min = V(-50, -40);
        scene.plate_max = V(50, 40);
      }
      break;
    case SeamShape::kTJunction:
      addSeam({V(-30, -20), V(30, -20)}, false);
      addSeam({V(0, -20), V(0, 30)}, false);
      break;
    case SeamShape::kWeld: {
      // A butt seam, a zig-zag fillet and an arc, all running towards +t; step contrasts
      // alternate so the four plates read bright, dark, bright, dark.
      addSeam({V(-25, -32), V(-20, 32)}, false, 1.0);
      addSeam({V(-8, -32), V(2, -12), V(-7, 6), V(3, 32)}, false, -1.0);
      const double half_angle = std::asin(32.0 / 38.0);
      addSeam(arcPoints(V(47, 0), 38.0, kPi + half_angle, kPi - half_angle), false, 1.0);
      break;
    }
  }
  const Status scene_status = scene.validate();
  SP_CHECK(scene_status.isOk(), "preset scene does not validate: ", scene_status.message());
  return scene;
}

// ---------------------------------------------------------------------------------------
// Rigs

StereoRig makeSyntheticStereoRig(double toe_in_deg) {
  StereoRig rig;
  PinholeCamera left;
  left.width = 640;
  left.height = 512;
  left.fx = 1000.0;
  left.fy = 1000.0;
  left.cx = 322.4;
  left.cy = 254.1;
  left.distortion = {-0.08, 0.02, 5e-4, -3e-4, 0.0, 0.0, 0.0, 0.0};
  PinholeCamera right = left;
  right.cx = 317.8;
  right.cy = 257.3;
  right.distortion = {-0.075, 0.018, -4e-4, 2e-4, 0.0, 0.0, 0.0, 0.0};
  rig.left = left;
  rig.right = right;
  // Rig frame: centres at x = -+40 mm, each optical axis turned towards the other.
  const double toe_in = toe_in_deg * kPi / 180.0;
  Isometry3 rig_from_left = Isometry3::Identity();
  rig_from_left.linear() = Eigen::AngleAxisd(toe_in, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig_from_left.translation() = Eigen::Vector3d(-40.0, 0.0, 0.0);
  Isometry3 rig_from_right = Isometry3::Identity();
  rig_from_right.linear() = Eigen::AngleAxisd(-toe_in, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig_from_right.translation() = Eigen::Vector3d(40.0, 0.0, 0.0);
  rig.right_from_left = rig_from_right.inverse() * rig_from_left;
  return rig;
}

Isometry3 stereoReferenceFromLeft(const StereoRig& rig) {
  const Eigen::Matrix3d left_from_right_rotation = rig.right_from_left.linear().transpose();
  const Eigen::Vector3d right_centre = -left_from_right_rotation * rig.right_from_left.translation();
  Isometry3 left_from_reference = Isometry3::Identity();
  left_from_reference.linear() =
      Eigen::Quaterniond::Identity().slerp(0.5, Eigen::Quaterniond(left_from_right_rotation)).toRotationMatrix();
  left_from_reference.translation() = right_centre / 2.0;
  return left_from_reference.inverse();
}

PsvsParameters makeSyntheticPsvs(double l_mm, double m_mm) {
  PsvsParameters parameters;
  parameters.image_width = 512;
  parameters.image_height = 512;
  parameters.a_u = 1000.0;
  parameters.a_v = 1000.0;
  parameters.u_l0 = 262.0;
  parameters.u_r0 = 250.0;
  parameters.v_0 = 256.0;
  parameters.b = 80.0;
  parameters.l = l_mm;
  parameters.m = m_mm;
  return parameters;
}

PinholeCamera psvsVirtualCamera(const PsvsParameters& parameters, PsvsView view) {
  PinholeCamera camera;
  camera.width = parameters.image_width;
  camera.height = parameters.image_height;
  camera.fx = parameters.a_u;
  camera.fy = parameters.a_v;
  camera.cx = view == PsvsView::kLeft ? parameters.u_l0 : parameters.u_r0;
  camera.cy = parameters.v_0;
  return camera;
}

Isometry3 psvsViewFromCamera(const PsvsParameters& parameters, PsvsView view) {
  const PsvsModel model(parameters);
  Isometry3 view_from_camera = Isometry3::Identity();
  view_from_camera.translation() = -(view == PsvsView::kLeft ? model.leftCentre() : model.rightCentre());
  return view_from_camera;
}

// ---------------------------------------------------------------------------------------
// Sampling

std::vector<Eigen::Vector2d> supersampleOffsets(int n) {
  SP_CHECK(n >= 1 && n <= 64, "sample grid n = ", n, ": must be in 1..64");
  std::vector<Eigen::Vector2d> offsets;
  offsets.reserve(static_cast<size_t>(n * n));
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      // Cell (i, j), shifted inside the cell by the other index: x = (i + (j + 0.5) / n) / n.
      offsets.emplace_back((i + (j + 0.5) / n) / n - 0.5, (j + (i + 0.5) / n) / n - 0.5);
    }
  }
  return offsets;
}

UndistortionMap::UndistortionMap(const PinholeCamera& camera) {
  const Status status = camera.validate();
  SP_CHECK(status.isOk(), "invalid camera: ", status.message());
  nodes_u_ = camera.width + 2;
  nodes_v_ = camera.height + 2;
  width_ = camera.width;
  height_ = camera.height;
  nodes_.resize(static_cast<size_t>(nodes_u_) * nodes_v_);
  cv::parallel_for_(cv::Range(0, nodes_v_), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      for (int i = 0; i < nodes_u_; ++i) {
        const Eigen::Vector2d pixel(i - 1.0, j - 1.0);
        nodes_[static_cast<size_t>(j) * nodes_u_ + i] = camera.undistort(camera.distortedFromPixel(pixel));
      }
    }
  });
}

Eigen::Vector2d UndistortionMap::normalized(double u, double v) const {
  SP_CHECK(u >= -1.0 && u <= width_ && v >= -1.0 && v <= height_, "pixel (", u, ", ", v, ") outside the map");
  const double fu = u + 1.0, fv = v + 1.0;
  const int i = std::min(static_cast<int>(fu), nodes_u_ - 2);
  const int j = std::min(static_cast<int>(fv), nodes_v_ - 2);
  const double a = fu - i, b = fv - j;
  const size_t base = static_cast<size_t>(j) * nodes_u_ + i;
  const Eigen::Vector2d& n00 = nodes_[base];
  const Eigen::Vector2d& n10 = nodes_[base + 1];
  const Eigen::Vector2d& n01 = nodes_[base + nodes_u_];
  const Eigen::Vector2d& n11 = nodes_[base + nodes_u_ + 1];
  return (1 - b) * ((1 - a) * n00 + a * n10) + b * ((1 - a) * n01 + a * n11);
}

// ---------------------------------------------------------------------------------------
// Renderer

namespace {

struct SegmentGeometry {
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  Eigen::Vector2d dir = Eigen::Vector2d::UnitX();  // unit
  double length = 0;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();  // bounding box
  // Pseudo-normals (sums of the adjacent left normals) at a and at the end: the side of a
  // point whose nearest point is a vertex.
  Eigen::Vector2d normal_a = Eigen::Vector2d::Zero(), normal_b = Eigen::Vector2d::Zero();
};

struct CompiledSeam {
  double half_width = 0;
  double intensity = 0;
  double half_contrast = 0;
  std::vector<SegmentGeometry> segments;
};

struct TextureWave {
  double fs, ft, phase;  // cycles per mm, turns
};

// sin(2 pi x) for |x| < 2^51, to ~1e-7: rounding by the 1.5 * 2^52 trick (plain SSE2,
// vectorizes), folded to a quarter turn, Taylor to degree 13.
inline double sinTurns(double x) {
  constexpr double kMagic = 6755399441055744.0;
  const double r = x - ((x + kMagic) - kMagic);
  const double magnitude = std::fabs(r);
  const double folded = std::copysign(std::min(magnitude, 0.5 - magnitude), r);
  const double y = 2.0 * kPi * folded;
  const double y2 = y * y;
  return y * (1.0 + y2 * (-1.0 / 6 +
                          y2 * (1.0 / 120 + y2 * (-1.0 / 5040 +
                                                  y2 * (1.0 / 362880 + y2 * (-1.0 / 39916800 + y2 / 6227020800.0))))));
}

// Distance^2 from p to the segment, and the side value whose sign says which side p is on.
inline void segmentQuery(const SegmentGeometry& g, const Eigen::Vector2d& p, double& distance2, double& side) {
  const Eigen::Vector2d ap = p - g.a;
  const double along = ap.dot(g.dir);
  if (along <= 0.0) {
    distance2 = ap.squaredNorm();
    side = ap.dot(g.normal_a);
  } else if (along >= g.length) {
    const Eigen::Vector2d bp = ap - g.length * g.dir;
    distance2 = bp.squaredNorm();
    side = bp.dot(g.normal_b);
  } else {
    const double c = cross2(g.dir, ap);
    distance2 = c * c;
    side = c;
  }
}

inline double boxDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const double dx = std::max({lo.x() - p.x(), 0.0, p.x() - hi.x()});
  const double dy = std::max({lo.y() - p.y(), 0.0, p.y() - hi.y()});
  return std::sqrt(dx * dx + dy * dy);
}

std::vector<SegmentGeometry> compileSegments(const std::vector<Eigen::Vector2d>& points, bool closed, bool with_rays) {
  std::vector<Eigen::Vector2d> vertices = points;
  if (with_rays) {
    // Open step edge: continue both ends far beyond the plate so that the curve divides
    // the plane; the continuations lie outside the plate (the polyline was clipped to it).
    constexpr double kFar = 1e6;
    const Eigen::Vector2d first_dir = (points[1] - points[0]).normalized();
    const Eigen::Vector2d last_dir = (points.back() - points[points.size() - 2]).normalized();
    vertices.insert(vertices.begin(), points.front() - kFar * first_dir);
    vertices.push_back(points.back() + kFar * last_dir);
  }
  const auto pairs = segmentsOf(vertices, closed);
  std::vector<SegmentGeometry> segments;
  for (const auto& [a, b] : pairs) {
    SegmentGeometry g;
    g.a = a;
    g.length = (b - a).norm();
    g.dir = (b - a) / g.length;
    g.lo = a.cwiseMin(b);
    g.hi = a.cwiseMax(b);
    segments.push_back(g);
  }
  const size_t n = segments.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d normal(-segments[i].dir.y(), segments[i].dir.x());
    segments[i].normal_a = normal;
    segments[i].normal_b = normal;
  }
  for (size_t i = 0; i < n; ++i) {
    const bool has_next = closed || i + 1 < n;
    if (!has_next) continue;
    SegmentGeometry& current = segments[i];
    SegmentGeometry& next = segments[(i + 1) % n];
    const Eigen::Vector2d n1(-current.dir.y(), current.dir.x());
    const Eigen::Vector2d n2(-next.dir.y(), next.dir.x());
    current.normal_b = n1 + n2;
    next.normal_a = n1 + n2;
  }
  return segments;
}

double signedDistance(const std::vector<SegmentGeometry>& segments, const Eigen::Vector2d& p) {
  double best = kInfinity, best_side = 1.0;
  for (const auto& g : segments) {
    double d2, side;
    segmentQuery(g, p, d2, side);
    if (d2 < best) {
      best = d2;
      best_side = side;
    }
  }
  return best_side >= 0.0 ? std::sqrt(best) : -std::sqrt(best);
}

}  // namespace

struct SceneRenderer::Compiled {
  Eigen::Vector2d plate_min, plate_max;
  Isometry3 plate_from_scene;
  double background = 0;
  double texture_mean = 0;
  double texture_amplitude = 0;  // of each wave
  std::vector<TextureWave> waves;
  std::vector<CompiledSeam> lines;
  std::vector<CompiledSeam> steps;

  // Distance field on a grid of cells over the plate (plus a margin): at each cell centre
  // the smallest (distance - half width) over the dark lines, capped at kFieldCap (a lower
  // bound), and each step edge's signed distance. Distances are 1-Lipschitz, so a pixel
  // whose samples all lie within `slack` of a cell centre is unaffected by a line when the
  // clearance exceeds the slack, and on one side of a step when |distance| does.
  Eigen::Vector2d field_origin;
  double cell = 1.0;
  double margin = 2.0;
  int nx = 0, ny = 0;
  std::vector<float> line_clearance;
  std::vector<std::vector<float>> step_distance;

  static constexpr double kFieldCap = 50.0;

  void buildField() {
    const Eigen::Vector2d extent = plate_max - plate_min;
    cell = std::max(0.5, std::sqrt((extent.x() + 4.0) * (extent.y() + 4.0) / 150000.0));
    margin = std::max(2.0 * cell, 1.0);
    field_origin = plate_min - Eigen::Vector2d::Constant(margin);
    nx = static_cast<int>(std::ceil((extent.x() + 2 * margin) / cell));
    ny = static_cast<int>(std::ceil((extent.y() + 2 * margin) / cell));
    const size_t cells = static_cast<size_t>(nx) * ny;
    line_clearance.assign(cells, static_cast<float>(kFieldCap));
    step_distance.assign(steps.size(), std::vector<float>(cells, 0.0f));
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> line_boxes;
    for (const auto& seam : lines) {
      Eigen::Vector2d lo = Eigen::Vector2d::Constant(kInfinity), hi = -lo;
      for (const auto& g : seam.segments) {
        lo = lo.cwiseMin(g.lo);
        hi = hi.cwiseMax(g.hi);
      }
      line_boxes.emplace_back(lo, hi);
    }
    cv::parallel_for_(cv::Range(0, ny), [&](const cv::Range& rows) {
      for (int iy = rows.start; iy < rows.end; ++iy) {
        for (int ix = 0; ix < nx; ++ix) {
          const size_t index = static_cast<size_t>(iy) * nx + ix;
          const Eigen::Vector2d centre = field_origin + cell * Eigen::Vector2d(ix + 0.5, iy + 0.5);
          double clearance = kFieldCap;
          for (size_t k = 0; k < lines.size(); ++k) {
            const double half_width = lines[k].half_width;
            if (boxDistance(centre, line_boxes[k].first, line_boxes[k].second) - half_width >= clearance) continue;
            for (const auto& g : lines[k].segments) {
              if (boxDistance(centre, g.lo, g.hi) - half_width >= clearance) continue;
              double d2, side;
              segmentQuery(g, centre, d2, side);
              clearance = std::min(clearance, std::sqrt(d2) - half_width);
            }
          }
          line_clearance[index] = static_cast<float>(clearance);
          for (size_t k = 0; k < steps.size(); ++k) {
            step_distance[k][index] = static_cast<float>(signedDistance(steps[k].segments, centre));
          }
        }
      }
    });
  }

  // The texture at n plate points (s, t): mean + sum of waves.
  void texture(const double* s, const double* t, double* out, int n) const {
    for (int i = 0; i < n; ++i) out[i] = 0.0;
    for (const TextureWave& wave : waves) {
      for (int i = 0; i < n; ++i) out[i] += sinTurns(wave.fs * s[i] + wave.ft * t[i] + wave.phase);
    }
    for (int i = 0; i < n; ++i) out[i] = texture_mean + texture_amplitude * out[i];
  }
};

SceneRenderer::SceneRenderer(const Scene& scene) : compiled_(std::make_unique<Compiled>()) {
  const Status status = scene.validate();
  SP_CHECK(status.isOk(), "invalid scene: ", status.message());
  Compiled& c = *compiled_;
  c.plate_min = scene.plate_min;
  c.plate_max = scene.plate_max;
  c.plate_from_scene = scene.camera_from_plate.inverse();
  c.background = scene.background_intensity;
  c.texture_mean = scene.texture.mean;
  c.texture_amplitude = scene.texture.rms * std::sqrt(2.0 / scene.texture.components);
  // Directions and (log) wavelengths stratified, so that every seed has texture across every
  // direction (dense stereo matches along rows and needs variation along them).
  SplitMix random{scene.texture.seed};
  const int count = scene.texture.components;
  std::vector<int> wavelength_stratum(static_cast<size_t>(count));
  std::iota(wavelength_stratum.begin(), wavelength_stratum.end(), 0);
  for (int k = count - 1; k > 0; --k) {
    std::swap(wavelength_stratum[static_cast<size_t>(k)],
              wavelength_stratum[static_cast<size_t>(random.next() % static_cast<std::uint64_t>(k + 1))]);
  }
  const double log_ratio = std::log(scene.texture.max_wavelength_mm / scene.texture.min_wavelength_mm);
  for (int k = 0; k < count; ++k) {
    const double wavelength =
        scene.texture.min_wavelength_mm *
        std::exp(log_ratio * (wavelength_stratum[static_cast<size_t>(k)] + random.uniform()) / count);
    const double direction = kPi * (k + random.uniform()) / count;
    const double phase = random.uniform();
    c.waves.push_back({std::cos(direction) / wavelength, std::sin(direction) / wavelength, phase});
  }
  for (const SceneSeam& seam : scene.seams) {
    CompiledSeam compiled;
    const auto points = visibleSeamPolyline(scene, seam);
    if (seam.style == SeamStyle::kDarkLine) {
      compiled.half_width = seam.width_mm / 2.0;
      compiled.intensity = seam.line_intensity;
      compiled.segments = compileSegments(points, seam.closed, false);
      c.lines.push_back(std::move(compiled));
    } else {
      compiled.half_contrast = seam.step_contrast / 2.0;
      compiled.segments = compileSegments(points, seam.closed, !seam.closed);
      c.steps.push_back(std::move(compiled));
    }
  }
  c.buildField();
}

SceneRenderer::~SceneRenderer() = default;

cv::Mat SceneRenderer::render(const PinholeCamera& camera, const Isometry3& view_from_scene,
                              const RenderOptions& options) const {
  const Status camera_status = camera.validate();
  SP_CHECK(camera_status.isOk(), "invalid camera: ", camera_status.message());
  const Status options_status = options.validate();
  SP_CHECK(options_status.isOk(), "invalid render options: ", options_status.message());
  const Compiled& c = *compiled_;

  // The ray (x, y, 1) of the view meets the plate at q + lambda * M (x, y, 1) with
  // lambda = -q_z / D_z > 0; as a homography: (s, t) = (h_s . n, h_t . n) / (h_d . n).
  const Isometry3 plate_from_view = c.plate_from_scene * view_from_scene.inverse();
  const Eigen::Vector3d q = plate_from_view.translation();
  const Eigen::Matrix3d m = plate_from_view.linear();
  const Eigen::Vector3d h_s = q.x() * m.row(2).transpose() - q.z() * m.row(0).transpose();
  const Eigen::Vector3d h_t = q.y() * m.row(2).transpose() - q.z() * m.row(1).transpose();
  const Eigen::Vector3d h_d = m.row(2).transpose();
  const double q_z = q.z();
  const double hs0 = h_s.x(), hs1 = h_s.y(), hs2 = h_s.z(), ht0 = h_t.x(), ht1 = h_t.y(), ht2 = h_t.z();
  const double hd0 = h_d.x(), hd1 = h_d.y(), hd2 = h_d.z();
  const double fx = camera.fx, fy = camera.fy, cx = camera.cx, cy = camera.cy, skew = camera.skew;
  const double plate_min_s = c.plate_min.x(), plate_min_t = c.plate_min.y();
  const double plate_max_s = c.plate_max.x(), plate_max_t = c.plate_max.y();
  std::optional<UndistortionMap> map;
  if (camera.hasDistortion()) map.emplace(camera);

  // Coarse points: 0 the pixel centre, 1..S^2 the samples, then the 4 pixel corners.
  const int n = options.supersample;
  const int samples = n * n;
  const int corners = 1 + samples;
  const int coarse_points = corners + 4;
  std::vector<double> coarse_u(coarse_points, 0.0), coarse_v(coarse_points, 0.0);
  {
    const auto offsets = supersampleOffsets(n);
    for (int i = 0; i < samples; ++i) {
      coarse_u[1 + i] = offsets[i].x();
      coarse_v[1 + i] = offsets[i].y();
    }
    const double corner_u[4] = {-0.5, 0.5, 0.5, -0.5}, corner_v[4] = {-0.5, -0.5, 0.5, 0.5};
    for (int k = 0; k < 4; ++k) {
      coarse_u[corners + k] = corner_u[k];
      coarse_v[corners + k] = corner_v[k];
    }
  }
  // Fine geometry samples, each with the coarse sample of its cell.
  const int fine_n = n * options.edge_refinement;
  const int fine = fine_n * fine_n;
  std::vector<double> fine_u(fine), fine_v(fine);
  std::vector<int> fine_cell(fine);
  {
    const auto offsets = supersampleOffsets(fine_n);
    for (int i = 0; i < fine; ++i) {
      fine_u[i] = offsets[i].x();
      fine_v[i] = offsets[i].y();
      const int cell_x = std::min(n - 1, static_cast<int>((offsets[i].x() + 0.5) * n));
      const int cell_y = std::min(n - 1, static_cast<int>((offsets[i].y() + 0.5) * n));
      fine_cell[i] = 1 + cell_y * n + cell_x;
    }
  }

  cv::Mat image(camera.height, camera.width, CV_32F);
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    const int capacity = std::max(coarse_points, fine);
    std::vector<double> nx(capacity), ny(capacity), s(capacity), t(capacity), hit(capacity), inside(capacity);
    std::vector<double> coarse_s(coarse_points), coarse_t(coarse_points), coarse_inside(coarse_points);
    std::vector<double> coarse_texture(coarse_points);
    struct LineCandidate {
      const SegmentGeometry* segment;
      double half_width2;
      double intensity;
    };
    std::vector<LineCandidate> line_candidates;
    std::vector<std::vector<const SegmentGeometry*>> step_candidates(c.steps.size());
    std::vector<double> fixed_side(c.steps.size());

    // Plate points of `count` rays at (col + du[i], row + dv[i]) into s, t; hit = 1 where the
    // ray meets the plane in front of the view, inside = 1 where also inside the plate.
    auto trace = [&](int col, int row, const double* du, const double* dv, int count) {
      if (map) {
        for (int i = 0; i < count; ++i) {
          const Eigen::Vector2d normalized = map->normalized(col + du[i], row + dv[i]);
          nx[i] = normalized.x();
          ny[i] = normalized.y();
        }
      } else {
        for (int i = 0; i < count; ++i) {
          ny[i] = (row + dv[i] - cy) / fy;
          nx[i] = (col + du[i] - cx - skew * ny[i]) / fx;
        }
      }
      const double* nxp = nx.data();
      const double* nyp = ny.data();
      double* sp = s.data();
      double* tp = t.data();
      double* hp = hit.data();
      double* ip = inside.data();
      for (int i = 0; i < count; ++i) {
        const double denominator = hd0 * nxp[i] + hd1 * nyp[i] + hd2;
        const double inverse = 1.0 / denominator;
        const double ps = (hs0 * nxp[i] + hs1 * nyp[i] + hs2) * inverse;
        const double pt = (ht0 * nxp[i] + ht1 * nyp[i] + ht2) * inverse;
        sp[i] = ps;
        tp[i] = pt;
        // NaN and inf fail the comparisons.
        hp[i] = q_z * denominator < 0.0 && std::abs(ps) < 1e12 && std::abs(pt) < 1e12 ? 1.0 : 0.0;
        ip[i] = hp[i] * (ps >= plate_min_s ? 1.0 : 0.0) * (ps <= plate_max_s ? 1.0 : 0.0) *
                (pt >= plate_min_t ? 1.0 : 0.0) * (pt <= plate_max_t ? 1.0 : 0.0);
      }
    };
    auto stepSide = [&](size_t k, const Eigen::Vector2d& p) {
      if (fixed_side[k] != 0.0) return fixed_side[k];
      double best = kInfinity, best_side = 1.0;
      for (const SegmentGeometry* g : step_candidates[k]) {
        double d2, side;
        segmentQuery(*g, p, d2, side);
        if (d2 < best) {
          best = d2;
          best_side = side;
        }
      }
      return best_side >= 0.0 ? 1.0 : -1.0;
    };

    for (int row = rows.start; row < rows.end; ++row) {
      float* out = image.ptr<float>(row);
      for (int col = 0; col < camera.width; ++col) {
        trace(col, row, coarse_u.data(), coarse_v.data(), coarse_points);
        const Eigen::Vector2d centre(s[0], t[0]);
        // The pixel's preimage on the plate is (to 1e-4 px with distortion) the convex quad of
        // its corners: the largest corner distance bounds every sample's distance to the centre.
        bool bounded = hit[0] != 0.0;
        double footprint = 0.0;
        int corners_inside = 0;
        bool all_left = true, all_right = true, all_above = true, all_below = true;
        for (int k = corners; k < coarse_points; ++k) {
          bounded = bounded && hit[k] != 0.0;
          footprint = std::max(footprint, std::hypot(s[k] - s[0], t[k] - t[0]));
          all_left = all_left && s[k] < plate_min_s;
          all_right = all_right && s[k] > plate_max_s;
          all_above = all_above && t[k] < plate_min_t;
          all_below = all_below && t[k] > plate_max_t;
        }
        footprint = footprint * (1.0 + 1e-3) + 1e-4;
        if (bounded) {
          for (int k = corners; k < coarse_points; ++k) {
            corners_inside += s[k] >= plate_min_s + 1e-4 && s[k] <= plate_max_s - 1e-4 && t[k] >= plate_min_t + 1e-4 &&
                              t[k] <= plate_max_t - 1e-4;
          }
          if (all_left || all_right || all_above || all_below) {
            out[col] = static_cast<float>(c.background);
            continue;
          }
        }
        std::copy(s.begin(), s.begin() + coarse_points, coarse_s.begin());
        std::copy(t.begin(), t.begin() + coarse_points, coarse_t.begin());
        std::copy(inside.begin(), inside.begin() + coarse_points, coarse_inside.begin());
        c.texture(coarse_s.data() + 1, coarse_t.data() + 1, coarse_texture.data() + 1, samples);

        // What the distance field proves for the whole pixel.
        bool lines_possible = !c.lines.empty();
        double slack = kInfinity;
        size_t cell_index = 0;
        if (bounded) {
          const double cell_x = (s[0] - c.field_origin.x()) / c.cell;
          const double cell_y = (t[0] - c.field_origin.y()) / c.cell;
          if (cell_x >= 0 && cell_x < c.nx && cell_y >= 0 && cell_y < c.ny) {
            const int ix = static_cast<int>(cell_x), iy = static_cast<int>(cell_y);
            cell_index = static_cast<size_t>(iy) * c.nx + ix;
            const Eigen::Vector2d cell_centre = c.field_origin + c.cell * Eigen::Vector2d(ix + 0.5, iy + 0.5);
            slack = (centre - cell_centre).norm() + footprint + 1e-6;
            if (c.line_clearance[cell_index] > slack) lines_possible = false;
          }
        }
        bool all_sides_fixed = true;
        double fixed_offset = 0.0;
        for (size_t k = 0; k < c.steps.size(); ++k) {
          fixed_side[k] = 0.0;
          step_candidates[k].clear();
          if (slack < kInfinity) {
            const double distance = c.step_distance[k][cell_index];
            if (std::abs(distance) > slack) {
              fixed_side[k] = distance >= 0 ? 1.0 : -1.0;
              fixed_offset += fixed_side[k] * c.steps[k].half_contrast;
              continue;
            }
            // Any sample's nearest segment lies within |distance| + 2 * slack of the centre.
            const double reach = std::abs(distance) + 2.0 * slack + 1e-6;
            for (const auto& g : c.steps[k].segments) {
              if (boxDistance(centre, g.lo, g.hi) <= reach) step_candidates[k].push_back(&g);
            }
          }
          if (step_candidates[k].empty()) {
            for (const auto& g : c.steps[k].segments) step_candidates[k].push_back(&g);
          }
          all_sides_fixed = false;
        }

        if (corners_inside == 4 && !lines_possible && all_sides_fixed) {
          // Only texture (and constant step offsets) in this pixel: the common case.
          double sum = 0.0;
          for (int i = 1; i <= samples; ++i) sum += coarse_texture[i];
          out[col] = static_cast<float>(sum / samples + fixed_offset);
          continue;
        }

        // A seam or the plate outline may cross the pixel: fine geometry samples.
        line_candidates.clear();
        if (lines_possible) {
          for (const auto& seam : c.lines) {
            const double reach = seam.half_width + footprint + 1e-6;
            for (const auto& g : seam.segments) {
              if (!bounded || boxDistance(centre, g.lo, g.hi) <= reach) {
                line_candidates.push_back({&g, seam.half_width * seam.half_width, seam.intensity});
              }
            }
          }
        }
        trace(col, row, fine_u.data(), fine_v.data(), fine);
        double sum = 0.0;
        for (int i = 0; i < fine; ++i) {
          if (inside[i] == 0.0) {
            sum += c.background;
            continue;
          }
          const Eigen::Vector2d p(s[i], t[i]);
          double covered = kInfinity;
          for (const auto& candidate : line_candidates) {
            double d2, side;
            segmentQuery(*candidate.segment, p, d2, side);
            if (d2 < candidate.half_width2) covered = std::min(covered, candidate.intensity);
          }
          if (covered < kInfinity) {
            sum += covered;
            continue;
          }
          const int cell = fine_cell[i];
          double value = coarse_texture[cell];
          if (coarse_inside[cell] == 0.0) c.texture(&s[i], &t[i], &value, 1);  // its cell's sample is off the plate
          for (size_t k = 0; k < c.steps.size(); ++k) value += stepSide(k, p) * c.steps[k].half_contrast;
          sum += value;
        }
        out[col] = static_cast<float>(sum / fine);
      }
    }
  });
  return image;
}

// ---------------------------------------------------------------------------------------
// Rig renderings, noise, conversion

cv::Mat renderPsvsView(const Scene& scene, const PsvsParameters& parameters, PsvsView view,
                       const RenderOptions& options) {
  const SceneRenderer renderer(scene);
  return renderer.render(psvsVirtualCamera(parameters, view), psvsViewFromCamera(parameters, view), options);
}

cv::Mat renderPsvsComplex(const Scene& scene, const PsvsParameters& parameters, const RenderOptions& options) {
  const SceneRenderer renderer(scene);
  const cv::Mat left = renderer.render(psvsVirtualCamera(parameters, PsvsView::kLeft),
                                       psvsViewFromCamera(parameters, PsvsView::kLeft), options);
  const cv::Mat right = renderer.render(psvsVirtualCamera(parameters, PsvsView::kRight),
                                        psvsViewFromCamera(parameters, PsvsView::kRight), options);
  cv::Mat complex = 0.5 * (left + right);
  addSensorNoise(complex, options.noise_sigma, options.noise_seed);
  return complex;
}

StereoImages renderStereo(const Scene& scene, const StereoRig& rig, const RenderOptions& options) {
  const Status status = rig.validate();
  SP_CHECK(status.isOk(), "invalid stereo rig: ", status.message());
  const SceneRenderer renderer(scene);
  StereoImages images;
  images.left = renderer.render(rig.left, Isometry3::Identity(), options);
  images.right = renderer.render(rig.right, rig.right_from_left, options);
  addSensorNoise(images.left, options.noise_sigma, options.noise_seed);
  addSensorNoise(images.right, options.noise_sigma, options.noise_seed ^ 0x5DEECE66DULL);
  return images;
}

void addSensorNoise(cv::Mat& image, double sigma, std::uint64_t seed) {
  SP_CHECK(image.type() == CV_32F, "sensor noise needs a CV_32F image");
  SP_CHECK(std::isfinite(sigma) && sigma >= 0, "noise sigma = ", sigma, ": must be finite and >= 0");
  if (sigma == 0.0) return;
  cv::RNG random(seed);
  cv::Mat noise(image.size(), CV_32F);
  random.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  image += noise;
}

cv::Mat toGrey8(const cv::Mat& image) {
  SP_CHECK(image.type() == CV_32F, "toGrey8 needs a CV_32F image");
  cv::Mat grey;
  image.convertTo(grey, CV_8U);
  return grey;
}

cv::Mat toGrey16(const cv::Mat& image) {
  SP_CHECK(image.type() == CV_32F, "toGrey16 needs a CV_32F image");
  cv::Mat grey;
  image.convertTo(grey, CV_16U, 257.0);
  return grey;
}

// ---------------------------------------------------------------------------------------
// Ground truth

GroundTruth computeGroundTruth(const Scene& scene, double spacing_mm) {
  const Status status = scene.validate();
  SP_CHECK(status.isOk(), "invalid scene: ", status.message());
  SP_CHECK(std::isfinite(spacing_mm) && spacing_mm > 0, "spacing_mm = ", spacing_mm, ": must be > 0");
  GroundTruth truth;
  truth.frame = scene.frame_description;
  truth.camera_from_plate = scene.camera_from_plate;
  for (const SceneSeam& seam : scene.seams) {
    SeamGroundTruth seam_truth;
    seam_truth.id = seam.id;
    seam_truth.style = seam.style;
    seam_truth.width_mm = seam.style == SeamStyle::kDarkLine ? seam.width_mm : 0.0;
    seam_truth.closed = seam.closed;
    seam_truth.colour = seam.colour;
    const auto polyline = visibleSeamPolyline(scene, seam);
    const auto segments = segmentsOf(polyline, seam.closed);
    for (const auto& [a, b] : segments) {
      seam_truth.vertex_indices.push_back(static_cast<int>(seam_truth.points.size()));
      const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing_mm - 1e-9)));
      for (int i = 0; i < steps; ++i) seam_truth.points.push_back(scene.cameraPoint(a + (b - a) * (double(i) / steps)));
    }
    if (!seam.closed) {
      seam_truth.vertex_indices.push_back(static_cast<int>(seam_truth.points.size()));
      seam_truth.points.push_back(scene.cameraPoint(polyline.back()));
    }
    truth.seams.push_back(std::move(seam_truth));
  }
  return truth;
}

Status writeGroundTruth(const std::filesystem::path& file, const GroundTruth& ground_truth) {
  return writeYamlFile(file, [&](cv::FileStorage& fs) {
    fs << "format"
       << "seampilot-ground-truth";
    fs << "version" << 1;
    fs << "frame" << ground_truth.frame;
    fs << "units"
       << "mm";
    fs << "camera_from_plate" << toCvMat(ground_truth.camera_from_plate.matrix());
    if (!ground_truth.command_line.empty()) fs << "command" << ground_truth.command_line;
    fs << "seams"
       << "[";
    for (const SeamGroundTruth& seam : ground_truth.seams) {
      cv::Mat points(static_cast<int>(seam.points.size()), 3, CV_64F);
      for (int i = 0; i < points.rows; ++i) {
        for (int k = 0; k < 3; ++k) points.at<double>(i, k) = seam.points[static_cast<size_t>(i)][k];
      }
      fs << "{";
      fs << "id" << seam.id;
      fs << "style" << toString(seam.style);
      fs << "width_mm" << seam.width_mm;
      fs << "closed" << (seam.closed ? 1 : 0);
      fs << "colour" << seam.colour;
      fs << "vertex_indices" << seam.vertex_indices;
      fs << "points" << points;
      fs << "}";
    }
    fs << "]";
    return Status::ok();
  });
}

Result<GroundTruth> readGroundTruth(const std::filesystem::path& file) {
  auto reader_result = YamlReader::open(file);
  if (!reader_result) return reader_result.status();
  const YamlReader& reader = *reader_result;
  GroundTruth truth;
  auto format = reader.readString("format");
  if (!format) return format.status();
  if (*format != "seampilot-ground-truth") return reader.error("format", "must be \"seampilot-ground-truth\"", *format);
  auto frame = reader.readOptionalString("frame");
  if (!frame) return frame.status();
  truth.frame = frame->value_or("");
  auto command = reader.readOptionalString("command");
  if (!command) return command.status();
  truth.command_line = command->value_or("");
  auto transform = reader.readRigidTransform("camera_from_plate");
  if (!transform) return transform.status();
  truth.camera_from_plate = *transform;
  const cv::FileNode seams = reader.node("seams");
  if (seams.empty() || !seams.isSeq()) return reader.error("seams", "must be a list of seams");
  std::set<int> ids;
  int index = 0;
  try {
    for (const cv::FileNode& node : seams) {
      const std::string prefix = detail::concat("seams[", index++, "].");
      auto fail = [&](const std::string& key, const std::string& what) {
        return Status::error(yamlKeyError(file, prefix + key, what));
      };
      if (!node.isMap()) return fail("", "must be a map");
      SeamGroundTruth seam;
      if (!node["id"].isInt()) return fail("id", "must be an integer");
      seam.id = static_cast<int>(node["id"]);
      if (!ids.insert(seam.id).second) return fail("id", detail::concat("id ", seam.id, " used twice"));
      if (!node["style"].isString()) return fail("style", "must be \"line\" or \"step\"");
      auto style = seamStyleFromString(static_cast<std::string>(node["style"]));
      if (!style) return fail("style", style.message());
      seam.style = *style;
      if (!node["width_mm"].isReal() && !node["width_mm"].isInt()) return fail("width_mm", "must be a number");
      seam.width_mm = static_cast<double>(node["width_mm"]);
      if (!std::isfinite(seam.width_mm) || seam.width_mm < 0) return fail("width_mm", "must be finite and >= 0");
      if (!node["closed"].isInt()) return fail("closed", "must be 0 or 1");
      const int closed = static_cast<int>(node["closed"]);
      if (closed != 0 && closed != 1) return fail("closed", "must be 0 or 1");
      seam.closed = closed == 1;
      if (!node["colour"].empty()) {
        if (!node["colour"].isString()) return fail("colour", "must be a \"#rrggbb\" string");
        seam.colour = static_cast<std::string>(node["colour"]);
      }
      cv::Mat points;
      if (node["points"].empty()) return fail("points", "missing");
      cv::read(node["points"], points);
      if (points.empty() || points.cols != 3 || points.rows < 2 || points.channels() != 1) {
        return fail("points",
                    detail::concat("must be an Nx3 matrix with N >= 2 (got ", points.rows, "x", points.cols, ")"));
      }
      points.convertTo(points, CV_64F);
      for (int i = 0; i < points.rows; ++i) {
        const Eigen::Vector3d point(points.at<double>(i, 0), points.at<double>(i, 1), points.at<double>(i, 2));
        if (!point.allFinite()) return fail("points", detail::concat("row ", i, " is not finite"));
        seam.points.push_back(point);
      }
      if (!node["vertex_indices"].empty()) {
        if (!node["vertex_indices"].isSeq()) return fail("vertex_indices", "must be a list of integers");
        for (const cv::FileNode& vertex : node["vertex_indices"]) {
          if (!vertex.isInt()) return fail("vertex_indices", "must be a list of integers");
          const int value = static_cast<int>(vertex);
          if (value < 0 || value >= points.rows)
            return fail("vertex_indices", detail::concat(value, " is out of range"));
          seam.vertex_indices.push_back(value);
        }
      }
      truth.seams.push_back(std::move(seam));
    }
  } catch (const cv::Exception& e) {
    return Status::error(file.string() + ": seams: " + e.what());
  }
  return truth;
}

// ---------------------------------------------------------------------------------------
// Whole scenes

Isometry3 syntheticFlangeFromCamera() {
  Isometry3 flange_from_camera = Isometry3::Identity();
  flange_from_camera.linear() = (Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(degToRadLocal(2.0), Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
  flange_from_camera.translation() = Eigen::Vector3d(-30.0, 88.0, 45.0);  // |t| ~ 103 mm
  return flange_from_camera;
}

Isometry3 syntheticWorldFromFlange() {
  Isometry3 world_from_flange = Isometry3::Identity();
  // Approach (z) axis pointing down at the table, turned 20 deg about the world vertical.
  world_from_flange.linear() = (Eigen::AngleAxisd(degToRadLocal(20.0), Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  world_from_flange.translation() = Eigen::Vector3d(700.0, 150.0, 640.0);
  return world_from_flange;
}

int countPointsOutsideImages(const SynthesizedScene& scene) {
  int outside = 0;
  auto inImage = [](const Eigen::Vector2d& pixel, int width, int height) {
    return pixel.allFinite() && pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() <= width - 1 && pixel.y() <= height - 1;
  };
  for (const auto& seam : scene.ground_truth.seams) {
    for (const auto& point : seam.points) {
      if (scene.psvs) {
        const PsvsModel model(*scene.psvs);
        const auto pixels = model.project(point);
        if (!pixels || !inImage(pixels->left, scene.psvs->image_width, scene.psvs->image_height) ||
            !inImage(pixels->right, scene.psvs->image_width, scene.psvs->image_height)) {
          ++outside;
        }
      } else if (scene.stereo) {
        const Eigen::Vector3d in_right = scene.stereo->right_from_left * point;
        if (point.z() <= 0 || in_right.z() <= 0 ||
            !inImage(scene.stereo->left.project(point), scene.stereo->left.width, scene.stereo->left.height) ||
            !inImage(scene.stereo->right.project(in_right), scene.stereo->right.width, scene.stereo->right.height)) {
          ++outside;
        }
      }
    }
  }
  return outside;
}

SynthesizedScene synthesize(const SynthesisOptions& options) {
  const Status status = options.validate();
  SP_CHECK(status.isOk(), "invalid synthesis options: ", status.message());
  SynthesizedScene result;
  result.options = options;
  Isometry3 camera_from_reference = Isometry3::Identity();
  if (options.rig == SynthRig::kPsvs) {
    result.psvs = makeSyntheticPsvs(options.l_mm, options.m_mm);
  } else {
    result.stereo = makeSyntheticStereoRig(options.toe_in_deg);
    camera_from_reference = stereoReferenceFromLeft(*result.stereo).inverse();
  }
  result.scene = makePresetScene(options.scene, camera_from_reference);
  result.scene.frame_description = options.rig == SynthRig::kPsvs
                                       ? "PSVS real camera (OpenCV frame: x right, y down, z forward)"
                                       : "left camera M1 (OpenCV frame: x right, y down, z forward)";
  const auto start = std::chrono::steady_clock::now();
  if (result.psvs) {
    result.complex = renderPsvsComplex(result.scene, *result.psvs, options.render);
  } else {
    StereoImages images = renderStereo(result.scene, *result.stereo, options.render);
    result.left = std::move(images.left);
    result.right = std::move(images.right);
  }
  result.render_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.ground_truth = computeGroundTruth(result.scene);
  result.ground_truth.command_line = options.command_line;
  result.flange_from_camera = syntheticFlangeFromCamera();
  result.world_from_flange = syntheticWorldFromFlange();
  result.points_outside_images = countPointsOutsideImages(result);
  return result;
}

namespace {

Status writePng(const std::filesystem::path& file, const cv::Mat& image, int bit_depth) {
  const cv::Mat grey = bit_depth == 16 ? toGrey16(image) : toGrey8(image);
  return writeFileAtomically(file, [&](const std::filesystem::path& temporary) {
    try {
      if (!cv::imwrite(temporary.string(), grey, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
        return Status::error(file.string() + ": cannot write the PNG image");
      }
    } catch (const cv::Exception& e) {
      return Status::error(file.string() + ": cannot write the PNG image: " + e.what());
    }
    return Status::ok();
  });
}

}  // namespace

Status writeSynthesizedScene(const std::filesystem::path& folder, const SynthesizedScene& scene) {
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error || !std::filesystem::is_directory(folder)) {
    return Status::error(folder.string() + ": cannot create the output folder" +
                         (error ? ": " + error.message() : std::string()));
  }
  const int bit_depth = scene.options.bit_depth;
  if (scene.psvs) {
    if (Status s = writePng(folder / "complex.png", scene.complex, bit_depth); !s) return s;
    if (Status s = writePsvsRig(folder / "psvs.yml", *scene.psvs); !s) return s;
  } else if (scene.stereo) {
    if (Status s = writePng(folder / "left.png", scene.left, bit_depth); !s) return s;
    if (Status s = writePng(folder / "right.png", scene.right, bit_depth); !s) return s;
    StereoRig rig = *scene.stereo;
    if (!rig.rectification) rig.rectification = rig.computeRectification();
    if (Status s = writeStereoRig(folder, rig); !s) return s;
  } else {
    SP_CHECK(false, "synthesized scene has no rig");
  }
  if (Status s = writeHandEye(folder / "handeye.yml", scene.flange_from_camera); !s) return s;
  if (Status s = writeFlangePose(folder / "flange.yml", scene.world_from_flange); !s) return s;
  return writeGroundTruth(folder / "ground_truth.yml", scene.ground_truth);
}

}  // namespace seampilot
