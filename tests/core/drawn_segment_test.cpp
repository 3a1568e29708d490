#include "seampilot/core/drawn_segment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "seampilot/core/rectification.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/core/weld_path.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

// Distance of p to the segment [a, b].
double distanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// Plate points away from the weld scene's seams, on its texture (two-camera test).
const Eigen::Vector2d kPlateStart(-35, -30), kPlateEnd(30, 28);

struct SegmentCheck {
  double start_error_mm = 0, end_error_mm = 0, worst_off_segment_mm = 0;
  size_t points = 0;
};

SegmentCheck checkPath(const SeamCorrespondence& correspondence, const MatchGeometry& geometry,
                       const Eigen::Vector3d& start, const Eigen::Vector3d& end) {
  PathOptions options;
  options.points = 25;
  auto path = computeSeamPath(correspondence, geometry, options);
  EXPECT_TRUE(path) << path.message();
  SegmentCheck check;
  if (!path) return check;
  check.points = path->points.size();
  check.start_error_mm = (path->points.front().position - start).norm();
  check.end_error_mm = (path->points.back().position - end).norm();
  for (const auto& point : path->points) {
    check.worst_off_segment_mm = std::max(check.worst_off_segment_mm, distanceToSegment(point.position, start, end));
  }
  return check;
}

// The stereo bound at the plate: 1 mm covers a 0.25 px disparity error at 400 mm
// (z^2 / (f b) = 2 mm/px for f = 1000 px, b = 80 mm).
constexpr double kEndpointToleranceMm = 1.0;
// Refined on a seam, the end points meet the seams' own target (max 1 mm, RMS 0.3 mm) with
// margin (an end point moves to its nearest whole row, up to half a pixel along the seam).
constexpr double kRefinedToleranceMm = 0.5;

TEST(DrawnSegment, PsvsEndPointsMatchedInEitherCopy) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kWeld;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey = toGrey8(scene.complex);
  const PsvsMatchGeometry geometry(*scene.psvs);
  // In a complex image the two views are superimposed: the plate's faint texture is the sum of
  // two unrelated patches and correlates poorly, so the segment joins two seam ends (features
  // both copies show clearly), a line from one seam's start to another's end.
  const auto& seams = scene.ground_truth.seams;
  ASSERT_GE(seams.size(), 2u);
  const Eigen::Vector3d start = seams[0].points.front(), end = seams[1].points.back();
  const auto start_pixels = geometry.model().project(start);
  const auto end_pixels = geometry.model().project(end);
  ASSERT_TRUE(start_pixels && end_pixels);
  for (bool left_copy : {false, true}) {
    const Eigen::Vector2d a = left_copy ? start_pixels->left : start_pixels->right;
    const Eigen::Vector2d b = left_copy ? end_pixels->left : end_pixels->right;
    auto correspondence = correspondDrawnSegment(grey, grey, {a.x(), a.y()}, {b.x(), b.y()}, geometry);
    ASSERT_TRUE(correspondence) << correspondence.message();
    EXPECT_EQ(correspondence->reference_role, left_copy ? ViewRole::kLeft : ViewRole::kRight);
    const SegmentCheck check = checkPath(*correspondence, geometry, start, end);
    std::printf("PSVS %s copy, correlation: start %.3f mm, end %.3f mm, off the segment %.3f mm\n",
                left_copy ? "left" : "right", check.start_error_mm, check.end_error_mm, check.worst_off_segment_mm);
    EXPECT_EQ(check.points, 25u);
    EXPECT_LE(check.start_error_mm, kEndpointToleranceMm);
    EXPECT_LE(check.end_error_mm, kEndpointToleranceMm);
    EXPECT_LE(check.worst_off_segment_mm, kEndpointToleranceMm);
    // The end points are on dark-line seams: refined along the rows, as the seams are.
    EndpointMatchOptions on_seam;
    on_seam.edge_profile = SeamProfile::kDarkLine;
    auto refined = correspondDrawnSegment(grey, grey, {a.x(), a.y()}, {b.x(), b.y()}, geometry, on_seam);
    ASSERT_TRUE(refined) << refined.message();
    const SegmentCheck refined_check = checkPath(*refined, geometry, start, end);
    std::printf("PSVS %s copy, refined on the seam: start %.3f mm, end %.3f mm, off the segment %.3f mm\n",
                left_copy ? "left" : "right", refined_check.start_error_mm, refined_check.end_error_mm,
                refined_check.worst_off_segment_mm);
    EXPECT_LE(refined_check.start_error_mm, kRefinedToleranceMm);
    EXPECT_LE(refined_check.end_error_mm, kRefinedToleranceMm);
  }
}

TEST(DrawnSegment, StereoEndPointsMatched) {
  SynthesisOptions options;
  options.rig = SynthRig::kStereo;
  options.scene.shape = SeamShape::kWeld;
  const SynthesizedScene scene = synthesize(options);
  const StereoRectifier rectifier(*scene.stereo);
  auto pair = rectifier.rectify(toGrey8(scene.left), toGrey8(scene.right));
  ASSERT_TRUE(pair) << pair.message();
  const RectifiedStereoGeometry geometry(rectifier.rectification());
  const Eigen::Vector3d start = scene.scene.cameraPoint(kPlateStart), end = scene.scene.cameraPoint(kPlateEnd);
  const Eigen::Vector2d a = scene.stereo->left.project(start), b = scene.stereo->left.project(end);
  auto correspondence = correspondDrawnSegment(pair->left, pair->right, rectifier.rectifiedFromLeft({a.x(), a.y()}),
                                               rectifier.rectifiedFromLeft({b.x(), b.y()}), geometry);
  ASSERT_TRUE(correspondence) << correspondence.message();
  const SegmentCheck check = checkPath(*correspondence, geometry, start, end);
  std::printf("stereo: start %.3f mm, end %.3f mm, off the segment %.3f mm\n", check.start_error_mm, check.end_error_mm,
              check.worst_off_segment_mm);
  EXPECT_LE(check.start_error_mm, kEndpointToleranceMm);
  EXPECT_LE(check.end_error_mm, kEndpointToleranceMm);
  EXPECT_LE(check.worst_off_segment_mm, kEndpointToleranceMm);
}

TEST(DrawnSegment, UnmatchableEndPointsAreRefused) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kStraight;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey = toGrey8(scene.complex);
  const PsvsMatchGeometry geometry(*scene.psvs);
  // A blank image: nothing to correlate (matchTemplate gives no score above the minimum).
  const cv::Mat blank(grey.size(), CV_8U, cv::Scalar(120));
  EXPECT_THAT(correspondDrawnSegment(blank, blank, {200, 200}, {220, 300}, geometry).message(),
              HasSubstr("start point"));
  // A repeated pattern along the rows: vertical stripes every 12 px match everywhere.
  cv::Mat stripes(grey.size(), CV_8U, cv::Scalar(200));
  for (int x = 0; x < stripes.cols; x += 12) cv::line(stripes, {x, 0}, {x, stripes.rows - 1}, 40, 3);
  EXPECT_THAT(matchEndpoint(stripes, stripes, {200, 200}, geometry).message(), HasSubstr("ambiguously"));
  EXPECT_THAT(matchEndpoint(grey, grey, {3, 200}, geometry).message(), HasSubstr("border"));
  EXPECT_THAT(correspondDrawnSegment(grey, grey, {200, 200}, {200.2, 200.3}, geometry).message(),
              HasSubstr("same pixel"));
  EXPECT_THAT(matchEndpoint(grey, grey(cv::Rect(0, 0, 100, 100)), {50, 50}, geometry).message(),
              HasSubstr("sizes differ"));
  cv::Mat grey_float;
  grey.convertTo(grey_float, CV_32F);
  EXPECT_THAT(matchEndpoint(grey, grey_float, {200, 200}, geometry).message(),
              HasSubstr("must both be 8-bit or both 32-bit float"));
  EndpointMatchOptions bad;
  bad.half_window = 1;
  EXPECT_THAT(matchEndpoint(grey, grey, {200, 200}, geometry, bad).message(), HasSubstr("half window"));
}

// ---- drawn arcs ----

// A circle in 3D: centre, unit normal, radius.
struct TrueCircle {
  Eigen::Vector3d centre, normal;
  double radius = 0;
  // Distance of p to the circle (not the disc).
  [[nodiscard]] double distance(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d r = p - centre;
    const double height = r.dot(normal);
    const double in_plane = (r - height * normal).norm();
    return std::hypot(height, in_plane - radius);
  }
};

// The correspondence of three exact 3D points seen by a PSVS (left copy as reference).
SeamCorrespondence exactArcCorrespondence(const PsvsMatchGeometry& geometry,
                                          const std::vector<Eigen::Vector3d>& points) {
  SeamCorrespondence correspondence;
  correspondence.shape = SeamCorrespondence::Shape::kArc;
  correspondence.reference_role = ViewRole::kLeft;
  std::vector<MatchedPoint> polyline;
  for (const Eigen::Vector3d& p : points) {
    const auto pixels = geometry.model().project(p);
    EXPECT_TRUE(pixels);
    if (!pixels) return correspondence;
    MatchedPoint point;
    point.reference = {pixels->left.x(), pixels->left.y()};
    point.other = {pixels->right.x(), pixels->right.y()};
    point.offset = point.measured_offset = point.other.x - point.reference.x;
    point.sigma_offset_px = 0.1;
    polyline.push_back(point);
  }
  correspondence.polylines.push_back(polyline);
  return correspondence;
}

TEST(CircularArc, CircleThroughExactPoints) {
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d centre(test::uniform(-100, 100), test::uniform(-100, 100), test::uniform(300, 500));
    const double radius = test::uniform(5, 80);
    const Eigen::Matrix3d rotation =
        Eigen::Quaterniond(test::gaussian(1), test::gaussian(1), test::gaussian(1), test::gaussian(1))
            .normalized()
            .toRotationMatrix();
    const Eigen::Vector3d u = rotation.col(0), v = rotation.col(1);
    // Minor and major arcs (up to 340 degrees), the through point anywhere between the ends.
    const double sweep = test::uniform(0.3, 5.9);
    const double through_angle = sweep * test::uniform(0.1, 0.9);
    auto on_circle = [&](double angle) { return centre + radius * (std::cos(angle) * u + std::sin(angle) * v); };
    auto arc = circularArcThrough(on_circle(0), on_circle(through_angle), on_circle(sweep));
    ASSERT_TRUE(arc) << arc.message();
    EXPECT_NEAR((arc->centre - centre).norm(), 0.0, 1e-9);
    EXPECT_NEAR(arc->radius, radius, 1e-9);
    EXPECT_NEAR(arc->through_angle, through_angle, 1e-9);
    EXPECT_NEAR(arc->sweep, sweep, 1e-9);
    EXPECT_NEAR(arc->length(), radius * sweep, 1e-9);
    EXPECT_NEAR((arc->pointAt(0) - on_circle(0)).norm(), 0.0, 1e-9);
    EXPECT_NEAR((arc->pointAt(arc->through_angle) - on_circle(through_angle)).norm(), 0.0, 1e-9);
    EXPECT_NEAR((arc->pointAt(arc->sweep) - on_circle(sweep)).norm(), 0.0, 1e-9);
    const TrueCircle truth{centre, rotation.col(2), radius};
    for (int k = 0; k <= 50; ++k) {
      const double angle = arc->sweep * k / 50;
      EXPECT_NEAR(truth.distance(arc->pointAt(angle)), 0.0, 1e-9);
      // The tangent is a unit vector along the circle, in the direction of travel.
      const Eigen::Vector3d tangent = arc->tangentAt(angle);
      EXPECT_NEAR(tangent.norm(), 1.0, 1e-12);
      EXPECT_NEAR(tangent.dot(arc->pointAt(angle) - centre), 0.0, 1e-9);
      EXPECT_GT(tangent.dot(arc->pointAt(angle + 1e-3) - arc->pointAt(angle - 1e-3)), 0.0);
    }
  }
}

TEST(CircularArc, CollinearAndCoincidentPointsAreRefused) {
  const Eigen::Vector3d a(0, 0, 400), b(10, 5, 405), c(20, 10, 410);
  EXPECT_THAT(circularArcThrough(a, b, c).message(), HasSubstr("collinear"));
  // Just below the bulge threshold (0.99e-3 of the chord off the line): still collinear.
  const Eigen::Vector3d chord = c - a;
  const Eigen::Vector3d off = chord.unitOrthogonal() * 0.99e-3 * chord.norm();
  EXPECT_THAT(circularArcThrough(a, b + off, c).message(), HasSubstr("collinear"));
  // Just above: a (very flat) arc through the three points.
  auto flat = circularArcThrough(a, b + off * (1.01 / 0.99), c);
  ASSERT_TRUE(flat) << flat.message();
  EXPECT_NEAR((flat->pointAt(flat->sweep) - c).norm(), 0.0, 1e-6);
  EXPECT_THAT(circularArcThrough(a, a, c).message(), HasSubstr("start and through points coincide"));
  EXPECT_THAT(circularArcThrough(a, b, a).message(), HasSubstr("start and end points coincide"));
  EXPECT_THAT(circularArcThrough(a, Eigen::Vector3d(NAN, 0, 0), c).message(), HasSubstr("finite"));
}

TEST(CircularArc, CollinearArcPathIsStraightOrRefused) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kArc;
  const SynthesizedScene scene = synthesize(options);
  const PsvsMatchGeometry geometry(*scene.psvs);
  const Eigen::Vector3d start = scene.scene.cameraPoint({-20, -20}), end = scene.scene.cameraPoint({20, 20});
  PathOptions path_options;
  path_options.points = 21;
  // Through point between the ends, on their line: the straight segment.
  auto straight = computeSeamPath(exactArcCorrespondence(geometry, {start, scene.scene.cameraPoint({5, 5}), end}),
                                  geometry, path_options);
  ASSERT_TRUE(straight) << straight.message();
  ASSERT_EQ(straight->points.size(), 21u);
  EXPECT_NEAR((straight->points.front().position - start).norm(), 0.0, 1e-6);
  EXPECT_NEAR((straight->points.back().position - end).norm(), 0.0, 1e-6);
  for (const PathPoint& point : straight->points) EXPECT_LE(distanceToSegment(point.position, start, end), 1e-6);
  // Through point beyond the end: no arc, no segment.
  auto beyond = computeSeamPath(exactArcCorrespondence(geometry, {start, scene.scene.cameraPoint({30, 30}), end}),
                                geometry, path_options);
  EXPECT_THAT(beyond.message(), HasSubstr("collinear"));
  EXPECT_THAT(beyond.message(), HasSubstr("the through point is not between the start and the end"));
  // Not three points.
  SeamCorrespondence two = exactArcCorrespondence(geometry, {start, end});
  EXPECT_THAT(computeSeamPath(two, geometry, path_options).message(),
              HasSubstr("a drawn arc needs one polyline of three points"));
}

struct ArcCheck {
  std::array<double, 3> point_error_mm{};  // start, through, end triangulated vs the truth
  double worst_off_circle_mm = 0;
  double spacing_spread_mm = 0;  // largest minus smallest distance between consecutive points
  bool ordered = true;           // angle about the true centre increases from start to end
};

ArcCheck checkArcPath(const SeamCorrespondence& correspondence, const MatchGeometry& geometry,
                      const std::array<Eigen::Vector3d, 3>& truth_points, const TrueCircle& circle, int points) {
  PathOptions options;
  options.points = points;
  auto path = computeSeamPath(correspondence, geometry, options);
  EXPECT_TRUE(path) << path.message();
  ArcCheck check;
  if (!path) return check;
  EXPECT_EQ(path->points.size(), static_cast<size_t>(points));
  EXPECT_EQ(path->dense_camera_points.size(), 3u);
  if (path->dense_camera_points.size() != 3) return check;
  for (size_t k = 0; k < 3; ++k) check.point_error_mm[k] = (path->dense_camera_points[k] - truth_points[k]).norm();
  // The path starts and ends at the triangulated end points.
  EXPECT_NEAR((path->points.front().position - path->dense_camera_points[0]).norm(), 0.0, 1e-9);
  EXPECT_NEAR((path->points.back().position - path->dense_camera_points[2]).norm(), 0.0, 1e-9);
  // Angles about the true circle's centre, from its start, in the direction of travel.
  const Eigen::Vector3d u = (truth_points[0] - circle.centre).normalized();
  Eigen::Vector3d v = circle.normal.cross(u);
  if (v.dot(truth_points[1] - circle.centre) < 0) v = -v;
  double min_step = std::numeric_limits<double>::infinity(), max_step = 0, last_angle = -1;
  for (size_t i = 0; i < path->points.size(); ++i) {
    const Eigen::Vector3d& p = path->points[i].position;
    check.worst_off_circle_mm = std::max(check.worst_off_circle_mm, circle.distance(p));
    const Eigen::Vector3d r = p - circle.centre;
    const double angle = std::atan2(r.dot(v), r.dot(u));
    if (i > 0) {
      if (!(angle > last_angle)) check.ordered = false;
      const double step = (p - path->points[i - 1].position).norm();
      min_step = std::min(min_step, step);
      max_step = std::max(max_step, step);
    }
    last_angle = angle;
    // x along the travel, a proper rotation.
    EXPECT_NEAR(path->points[i].rotation.determinant(), 1.0, 1e-9);
  }
  check.spacing_spread_mm = max_step - min_step;
  return check;
}

// The arc scene's seam: 120 degrees of a 35 mm circle about (-25, 0) on the plate.
TrueCircle arcSceneCircle(const SynthesizedScene& scene) {
  return {scene.scene.cameraPoint({-25, 0}), scene.scene.camera_from_plate.linear() * Eigen::Vector3d::UnitZ(), 35.0};
}

std::array<Eigen::Vector3d, 3> arcScenePoints(const SynthesizedScene& scene) {
  const auto& seam = scene.ground_truth.seams.at(0);
  // Start, middle (angle 0: (10, 0) on the plate) and end of the seam.
  return {seam.points.front(), scene.scene.cameraPoint({10, 0}), seam.points.back()};
}

// The off-circle bound: the circle through three points each within e of the truth stays
// within about e of the true circle between them (the circle through them moves by at most
// the largest point error at the points and, over a 120 degree arc, by no more in between).
TEST(DrawnArc, PsvsArcMatchedByThreePointsIsTheTrueCircle) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kArc;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey = toGrey8(scene.complex);
  const PsvsMatchGeometry geometry(*scene.psvs);
  const TrueCircle circle = arcSceneCircle(scene);
  const auto truth = arcScenePoints(scene);
  for (const Eigen::Vector3d& p : truth) ASSERT_NEAR(circle.distance(p), 0.0, 1e-6);
  for (bool left_copy : {false, true}) {
    std::array<cv::Point2d, 3> drawn;
    for (size_t k = 0; k < 3; ++k) {
      const auto pixels = geometry.model().project(truth[k]);
      ASSERT_TRUE(pixels);
      const Eigen::Vector2d p = left_copy ? pixels->left : pixels->right;
      drawn[k] = {p.x(), p.y()};
    }
    // Correlation alone (profile auto). Refined on the dark line (edge_profile) the points
    // come out worse, not better (the through point 0.76 mm, an end 1.41 mm: see
    // docs/seam-to-path.md, Known limits), so that case is not held to a bound.
    auto correspondence = correspondDrawnArc(grey, grey, drawn[0], drawn[1], drawn[2], geometry);
    ASSERT_TRUE(correspondence) << correspondence.message();
    EXPECT_EQ(correspondence->shape, SeamCorrespondence::Shape::kArc);
    EXPECT_EQ(correspondence->reference_role, left_copy ? ViewRole::kLeft : ViewRole::kRight);
    const ArcCheck check = checkArcPath(*correspondence, geometry, truth, circle, 41);
    std::printf(
        "PSVS arc, %s copy: start %.3f, through %.3f, end %.3f mm; off the circle %.3f mm; spacing "
        "spread %.2g mm\n",
        left_copy ? "left" : "right", check.point_error_mm[0], check.point_error_mm[1], check.point_error_mm[2],
        check.worst_off_circle_mm, check.spacing_spread_mm);
    for (double error : check.point_error_mm) EXPECT_LE(error, kEndpointToleranceMm);
    EXPECT_LE(check.worst_off_circle_mm, kEndpointToleranceMm);
    EXPECT_LE(check.spacing_spread_mm, 1e-9);
    EXPECT_TRUE(check.ordered);
  }
}

TEST(DrawnArc, StereoArcMatchedByThreePointsIsTheTrueCircle) {
  SynthesisOptions options;
  options.rig = SynthRig::kStereo;
  options.scene.shape = SeamShape::kArc;
  const SynthesizedScene scene = synthesize(options);
  const StereoRectifier rectifier(*scene.stereo);
  auto pair = rectifier.rectify(toGrey8(scene.left), toGrey8(scene.right));
  ASSERT_TRUE(pair) << pair.message();
  const RectifiedStereoGeometry geometry(rectifier.rectification());
  const TrueCircle circle = arcSceneCircle(scene);
  const auto truth = arcScenePoints(scene);
  std::array<cv::Point2d, 3> drawn;
  for (size_t k = 0; k < 3; ++k) {
    const Eigen::Vector2d p = scene.stereo->left.project(truth[k]);
    drawn[k] = rectifier.rectifiedFromLeft({p.x(), p.y()});
  }
  auto correspondence = correspondDrawnArc(pair->left, pair->right, drawn[0], drawn[1], drawn[2], geometry);
  ASSERT_TRUE(correspondence) << correspondence.message();
  const ArcCheck check = checkArcPath(*correspondence, geometry, truth, circle, 41);
  std::printf("stereo arc: start %.3f, through %.3f, end %.3f mm; off the circle %.3f mm; spacing spread %.2g mm\n",
              check.point_error_mm[0], check.point_error_mm[1], check.point_error_mm[2], check.worst_off_circle_mm,
              check.spacing_spread_mm);
  for (double error : check.point_error_mm) EXPECT_LE(error, kEndpointToleranceMm);
  EXPECT_LE(check.worst_off_circle_mm, kEndpointToleranceMm);
  EXPECT_LE(check.spacing_spread_mm, 1e-9);
  EXPECT_TRUE(check.ordered);
}

TEST(DrawnArc, UnmatchableOrDegeneratePointsAreRefused) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kArc;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey = toGrey8(scene.complex);
  const PsvsMatchGeometry geometry(*scene.psvs);
  const auto truth = arcScenePoints(scene);
  std::array<cv::Point2d, 3> drawn;
  for (size_t k = 0; k < 3; ++k) {
    const Eigen::Vector2d p = geometry.model().project(truth[k])->right;
    drawn[k] = {p.x(), p.y()};
  }
  const cv::Mat blank(grey.size(), CV_8U, cv::Scalar(120));
  EXPECT_THAT(correspondDrawnArc(blank, blank, drawn[0], drawn[1], drawn[2], geometry).message(),
              HasSubstr("start point"));
  EXPECT_THAT(correspondDrawnArc(grey, grey, drawn[0], {3, drawn[1].y}, drawn[2], geometry).message(),
              HasSubstr("through point"));
  EXPECT_THAT(correspondDrawnArc(grey, grey, drawn[0], drawn[1], {drawn[2].x, 3}, geometry).message(),
              HasSubstr("end point"));
  EXPECT_THAT(correspondDrawnArc(grey, grey, drawn[0], drawn[1], drawn[0] + cv::Point2d(0.3, 0.2), geometry).message(),
              HasSubstr("start point"));
  EXPECT_THAT(correspondDrawnArc(grey, grey, drawn[0], drawn[1], drawn[0] + cv::Point2d(0.3, 0.2), geometry).message(),
              HasSubstr("same pixel"));
  // Start in one copy, through and end in the other: the through point is searched in the
  // start's view role and has no match there.
  const Eigen::Vector2d left_start = geometry.model().project(truth[0])->left;
  EXPECT_THAT(correspondDrawnArc(grey, grey, {left_start.x(), left_start.y()}, drawn[1], drawn[2], geometry).message(),
              HasSubstr("through point"));
}

}  // namespace
}  // namespace seampilot
