#include "seampilot/core/correspondence.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scene_fixtures.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

struct PsvsCase {
  SeamShape shape;
  SeamStyle style;
  double l = 0, m = 0;
};

struct Measured {
  test::ErrorStats error;
  SeamCorrespondence correspondence;
};

std::vector<Measured> runPsvs(const PsvsCase& c, bool click_left_copy, std::string* failure = nullptr) {
  SynthesisOptions options;
  options.rig = SynthRig::kPsvs;
  options.scene.shape = c.shape;
  options.scene.style = c.style;
  options.l_mm = c.l;
  options.m_mm = c.m;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey8 = toGrey8(scene.complex);
  const cv::Mat1b edges = test::edgesForStyle(grey8, c.style);
  const PsvsMatchGeometry geometry(*scene.psvs);
  std::vector<Measured> results;
  for (const auto& truth : scene.ground_truth.seams) {
    // Click on the copy of the seam's middle point.
    const auto pixels = geometry.model().project(truth.points[truth.points.size() / 2]);
    const Eigen::Vector2d click = click_left_copy ? pixels->left : pixels->right;
    const auto seam = test::componentNear(edges, {click.x(), click.y()});
    EXPECT_GT(seam.size(), 20u);
    const auto correspondence = correspondSeam({grey8, grey8, edges, edges}, seam, geometry);
    if (!correspondence) {
      if (failure) *failure = correspondence.message();
      ADD_FAILURE() << correspondence.message();
      continue;
    }
    std::vector<Eigen::Vector3d> points;
    for (const auto& polyline : correspondence->polylines) {
      for (const auto& point : polyline) {
        auto triangulated = geometry.triangulate(correspondence->reference_role, point.reference, point.other);
        if (triangulated) points.push_back(triangulated->camera_point);
      }
    }
    results.push_back({test::errorAgainst(points, truth), *correspondence});
  }
  return results;
}

TEST(Correspondence, PsvsStraightDarkLineEitherCopy) {
  for (bool left_copy : {false, true}) {
    const auto results = runPsvs({SeamShape::kStraight, SeamStyle::kDarkLine}, left_copy);
    ASSERT_EQ(results.size(), 1u);
    const auto& r = results[0];
    EXPECT_EQ(r.correspondence.reference_role, left_copy ? ViewRole::kLeft : ViewRole::kRight);
    EXPECT_GT(r.error.count, 100u);
    EXPECT_LE(r.error.rms, 0.3) << "max " << r.error.max;
    EXPECT_LE(r.error.max, 1.0);
    std::printf("straight %s copy: %zu points, rms %.3f mm, max %.3f mm, seeds %d\n", left_copy ? "left" : "right",
                r.error.count, r.error.rms, r.error.max, r.correspondence.seed_count);
  }
}

TEST(Correspondence, PsvsShapesAndStyles) {
  for (SeamShape shape : {SeamShape::kArc, SeamShape::kPolyline, SeamShape::kSquare}) {
    for (SeamStyle style : {SeamStyle::kDarkLine}) {
      const auto results = runPsvs({shape, style}, false);
      for (const auto& r : results) {
        std::printf("%s/%s: %zu points, rms %.3f, max %.3f, dropped %d\n", toString(shape).c_str(),
                    toString(style).c_str(), r.error.count, r.error.rms, r.error.max, r.correspondence.dropped_points);
        EXPECT_LE(r.error.rms, 0.3) << toString(shape);
        EXPECT_LE(r.error.max, 1.0) << toString(shape);
      }
    }
  }
}

}  // namespace
}  // namespace seampilot
