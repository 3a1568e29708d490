// Path points (seed 000 §2.3): from a seam's correspondence to an ordered 3D weld path.
//
//  - triangulate every matched point (PSVS eqs. 7-9 or the rectified stereo rig);
//  - select N points equally spaced by 3D arc length over the seam's polylines (a closed
//    seam returns to its start); a drawn arc: on the 3D circle through its three points;
//  - orient each point: x along the path tangent, z the torch approach (default the
//    camera's optical axis, or a fixed world direction), y = z x x; then the welder's work
//    angle (about x) and travel angle (about y): camera_R_point = [x y z] Rx(work) Ry(travel);
//  - map to the world with W_T_P = W_T_F * F_T_C * C_T_P (eq. 10) when the hand-eye and
//    flange poses are given, and take yaw, pitch, roll by eqs. 13-15.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/correspondence.h"
#include "seampilot/core/euler.h"
#include "seampilot/core/transform.h"

namespace seampilot {

enum class ApproachMode {
  kCameraAxis,      // the torch approaches along the camera's optical axis
  kWorldDirection,  // along a fixed world direction (needs hand-eye and flange)
};

struct PathOptions {
  int points = 100;  // N, 3..1000 (seed 000 §3 step 7)
  ApproachMode approach = ApproachMode::kCameraAxis;
  Eigen::Vector3d world_approach{0, 0, -1};  // kWorldDirection: torch z axis in the world (down)
  double work_angle_deg = 0.0;
  double travel_angle_deg = 0.0;
  std::optional<Isometry3> flange_from_camera;  // F_T_C (handeye.yml)
  std::optional<Isometry3> world_from_flange;   // W_T_F (flange.yml)
  double tangent_half_length_mm = 2.0;          // arc length on each side for the tangent

  [[nodiscard]] Status validate() const;
};

struct PathPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // mm, in the path's frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // frame_R_point
  SeedEuler angles;                                        // radians (files write degrees)
  double residual_px = 0.0;                                // reprojection residual of the measured pixel pair
  double sigma_mm = 0.0;                                   // depth standard deviation
  cv::Point2d reference_pixel;                             // where the point is in the reference view (sub-pixel)
  cv::Point2d other_pixel;
  int polyline = 0;           // which stretch of the seam (orderSeam)
  bool interpolated = false;  // no direct match: from neighbours along the seam
};

struct SeamPath {
  int seam_id = 0;
  std::string colour = "#ff0000";
  std::string frame;       // "world" or the camera frame's name
  double length_mm = 0.0;  // 3D arc length of the seam
  std::vector<PathPoint> points;
  // Dense triangulated points of the correspondence (camera frame), for plots and checks.
  std::vector<Eigen::Vector3d> dense_camera_points;
};

// The circle through three 3D points, travelled from `start` through `through` to `end`:
// point(angle) = centre + radius (cos(angle) u + sin(angle) v), angle 0 at the start,
// increasing towards the through point (through_angle) and the end (sweep, < 2 pi).
struct CircularArc3 {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_axis = Eigen::Vector3d::UnitX();  // unit, centre to start
  Eigen::Vector3d v_axis = Eigen::Vector3d::UnitY();  // unit, in the plane, perpendicular to u
  double radius = 0;
  double through_angle = 0;  // radians, in (0, sweep)
  double sweep = 0;          // radians, in (0, 2 pi)
  [[nodiscard]] Eigen::Vector3d pointAt(double angle) const;
  [[nodiscard]] Eigen::Vector3d tangentAt(double angle) const;  // unit, in the direction of travel
  [[nodiscard]] double length() const { return radius * sweep; }
};

// Below this bulge (the through point's distance from the line through start and end, over
// the start-end distance) three points are taken as collinear: 1e-3 is 0.1 mm on a 100 mm
// chord, below what a drawn arc's triangulated points resolve.
inline constexpr double kMinArcBulge = 1e-3;

// Errors (Status): two of the points within 1e-9 mm (or not finite); a bulge below
// kMinArcBulge ("collinear", with the bulge).
Result<CircularArc3> circularArcThrough(const Eigen::Vector3d& start, const Eigen::Vector3d& through,
                                        const Eigen::Vector3d& end);

// A correspondence of Shape::kArc: its three points are triangulated and the path's N points
// are spaced equally by arc length on the 3D circle through them, from the start through the
// middle point to the end, each oriented by the circle's tangent (x) as the straight case.
// Collinear in 3D (a bulge below kMinArcBulge) with the through point between the ends: the
// path is the straight segment from start to end (it differs from any arc through the three
// points by at most the bulge); with the through point outside: an error.
//
// Errors (Status): N out of range, no point could be triangulated (behind the camera),
// a seam shorter than a millimetre, world direction without hand-eye and flange,
// hand-eye without flange (or the other way round); an arc: not three points, a point that
// cannot be triangulated, collinear points with the through point outside the ends.
Result<SeamPath> computeSeamPath(const SeamCorrespondence& correspondence, const MatchGeometry& geometry,
                                 const PathOptions& options, const std::string& camera_frame_name = "camera");

}  // namespace seampilot
