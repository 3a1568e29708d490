#include "seampilot/core/drawn_segment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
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

}  // namespace
}  // namespace seampilot
