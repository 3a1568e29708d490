#include "seampilot/core/correspondence.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <thread>

#include "scene_fixtures.h"
#include "seampilot/core/rectification.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

// A scene other than the presets the thresholds were measured on: another texture (seed)
// and another plate placement within the targets' 350-450 mm.
struct SceneVariant {
  std::uint64_t texture_seed = 1;
  std::optional<double> distance_mm, tilt_deg, tilt_axis_deg, spin_deg;

  void applyTo(SceneParameters& scene) const {
    scene.texture.seed = texture_seed;
    if (distance_mm) scene.distance_mm = *distance_mm;
    if (tilt_deg) scene.tilt_deg = *tilt_deg;
    if (tilt_axis_deg) scene.tilt_axis_deg = *tilt_axis_deg;
    if (spin_deg) scene.spin_deg = *spin_deg;
  }
};

struct PsvsCase {
  SeamShape shape;
  SeamStyle style;
  double l = 0, m = 0;
  SceneVariant variant = {};
};

struct Measured {
  test::ErrorStats error;
  SeamCorrespondence correspondence;
  std::vector<Eigen::Vector3d> points;  // triangulated, camera frame
};

// What a test changes in a PSVS run: the edge image before the click (a copy's edge lost
// where the edge detector would lose it), the correspondence options.
struct PsvsRunEdits {
  std::function<void(cv::Mat1b& edges, const PsvsModel& model, const SeamGroundTruth& truth)> edit_edges;
  CorrespondenceOptions options;
};

std::vector<Measured> runPsvs(const PsvsCase& c, bool click_left_copy, std::string* failure = nullptr,
                              const PsvsRunEdits& edits = {}) {
  SynthesisOptions options;
  options.rig = SynthRig::kPsvs;
  options.scene.shape = c.shape;
  options.scene.style = c.style;
  options.l_mm = c.l;
  options.m_mm = c.m;
  c.variant.applyTo(options.scene);
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey8 = toGrey8(scene.complex);
  cv::Mat1b edges = test::edgesForStyle(grey8, c.style);
  const PsvsMatchGeometry geometry(*scene.psvs);
  if (c.style == SeamStyle::kStepEdge) {
    std::vector<cv::Point2d> left_outline, right_outline;
    for (const auto& point : test::plateOutline(scene.scene)) {
      const auto pixels = geometry.model().project(point);
      if (!pixels) continue;
      left_outline.emplace_back(pixels->left.x(), pixels->left.y());
      right_outline.emplace_back(pixels->right.x(), pixels->right.y());
    }
    test::eraseNear(edges, left_outline, 3);
    test::eraseNear(edges, right_outline, 3);
  }
  if (edits.edit_edges) {
    for (const auto& truth : scene.ground_truth.seams) edits.edit_edges(edges, geometry.model(), truth);
  }
  std::vector<Measured> results;
  for (const auto& truth : scene.ground_truth.seams) {
    // Click on the copy of the seam's middle point.
    const auto pixels = geometry.model().project(truth.points[truth.points.size() / 2]);
    const Eigen::Vector2d click = click_left_copy ? pixels->left : pixels->right;
    const auto seam = test::componentNear(edges, {click.x(), click.y()});
    EXPECT_GT(seam.size(), 20u);
    const auto correspondence = correspondSeam({grey8, grey8, edges, edges}, seam, geometry, edits.options);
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
    // A T-junction's bar and stem are one connected edge: a click picks both.
    const bool junction = c.shape == SeamShape::kTJunction;
    results.push_back(
        {junction ? test::errorAgainst(points, scene.ground_truth.seams) : test::errorAgainst(points, truth),
         *correspondence, points});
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
    // A near-vertical line crosses every scanline: nearly all its points are measured, not
    // fitted (a stray measurement once made the rest of the seam fail the row test).
    size_t direct = 0, total = 0;
    for (const auto& polyline : r.correspondence.polylines) {
      for (const auto& point : polyline) direct += point.interpolated ? 0 : 1;
      total += polyline.size();
    }
    EXPECT_GE(static_cast<double>(direct), 0.8 * static_cast<double>(total));
    std::printf("straight %s copy: %zu points (%zu measured directly), rms %.3f mm, max %.3f mm, seeds %d\n",
                left_copy ? "left" : "right", r.error.count, direct, r.error.rms, r.error.max,
                r.correspondence.seed_count);
  }
}

}  // namespace
}  // namespace seampilot

namespace seampilot {
namespace {

TEST(Correspondence, PsvsWithRefractionTerms) {
  for (SeamShape shape : {SeamShape::kStraight, SeamShape::kPolyline}) {
    const auto results = runPsvs({shape, SeamStyle::kDarkLine, 2.0, 1.0}, false);
    ASSERT_FALSE(results.empty());
    for (const auto& r : results) {
      std::printf("l,m %s: %zu points, rms %.3f, max %.3f\n", toString(shape).c_str(), r.error.count, r.error.rms,
                  r.error.max);
      EXPECT_LE(r.error.rms, 0.3) << toString(shape);
      EXPECT_LE(r.error.max, 1.0) << toString(shape);
    }
  }
}

std::vector<test::ErrorStats> runStereo(SeamShape shape, SeamStyle style, std::optional<double> spin_deg = {},
                                        std::vector<SeamCorrespondence>* correspondences = nullptr,
                                        const SceneVariant& variant = {}) {
  std::vector<test::ErrorStats> errors;
  {
    {
      SynthesisOptions options;
      options.rig = SynthRig::kStereo;
      options.scene.shape = shape;
      options.scene.style = style;
      variant.applyTo(options.scene);
      if (spin_deg) options.scene.spin_deg = *spin_deg;
      const SynthesizedScene scene = synthesize(options);
      const StereoRectifier rectifier(*scene.stereo);
      auto pair = rectifier.rectify(toGrey8(scene.left), toGrey8(scene.right));
      if (!pair) {
        ADD_FAILURE() << pair.message();
        return errors;
      }
      cv::Mat1b left_edges = test::edgesForStyle(pair->left, style);
      if (style == SeamStyle::kStepEdge) {  // the user erases the plate's outline in the view they pick in
        std::vector<cv::Point2d> outline;
        for (const auto& point : test::plateOutline(scene.scene)) {
          const Eigen::Vector2d pixel = scene.stereo->left.project(point);
          outline.push_back(rectifier.rectifiedFromLeft({pixel.x(), pixel.y()}));
        }
        test::eraseNear(left_edges, outline, 3);
      }
      const cv::Mat1b right_edges = test::edgesForStyle(pair->right, style);
      const RectifiedStereoGeometry geometry(rectifier.rectification());
      for (const auto& truth : scene.ground_truth.seams) {
        const Eigen::Vector3d mid = truth.points[truth.points.size() / 2];
        const Eigen::Vector2d click = scene.stereo->left.project(mid);
        const cv::Point2d rectified_click = rectifier.rectifiedFromLeft({click.x(), click.y()});
        const auto seam = test::componentNear(left_edges, rectified_click);
        EXPECT_GT(seam.size(), 20u);
        auto correspondence = correspondSeam({pair->left, pair->right, left_edges, right_edges}, seam, geometry);
        if (!correspondence) {
          ADD_FAILURE() << correspondence.message();
          continue;
        }
        std::vector<Eigen::Vector3d> points;
        for (const auto& polyline : correspondence->polylines)
          for (const auto& point : polyline) {
            auto t = geometry.triangulate(ViewRole::kLeft, point.reference, point.other);
            if (t) points.push_back(t->camera_point);
          }
        const auto error = test::errorAgainst(points, truth);
        std::printf("stereo %s/%s: %zu points, rms %.3f, max %.3f, dropped %d\n", toString(shape).c_str(),
                    toString(style).c_str(), error.count, error.rms, error.max, correspondence->dropped_points);
        errors.push_back(error);
        if (correspondences) correspondences->push_back(*correspondence);
      }
    }
  }
  return errors;
}

// Issue 3's targets (the tests below and the sweeps).
constexpr size_t kMinPoints = 30;  // more than this
constexpr double kMaxRmsMm = 0.3;
constexpr double kMaxErrorMm = 1.0;
constexpr double kMinCoverage = 0.95;

// Issue 3's accuracy targets: 3D RMS <= 0.3 mm and max <= 1 mm over every output point...
void expectAccuracy(const std::vector<test::ErrorStats>& errors, const std::string& label) {
  ASSERT_FALSE(errors.empty()) << label;
  for (const auto& e : errors) {
    std::printf("%s: %zu points, rms %.3f mm, max %.3f mm, covers %.1f %%\n", label.c_str(), e.count, e.rms, e.max,
                100 * e.coverage);
    EXPECT_GT(e.count, kMinPoints) << label;
    EXPECT_LE(e.rms, kMaxRmsMm) << label;
    EXPECT_LE(e.max, kMaxErrorMm) << label;
  }
}

// ...with the seam covered end to end: 95 % of the true seam has an output point within
// 1 mm (an open step seam's ends are on the plate's outline, erased 3 px around).
void expectCovered(const std::vector<test::ErrorStats>& errors, const std::string& label) {
  for (const auto& e : errors) EXPECT_GE(e.coverage, kMinCoverage) << label;
}

void expectTargets(const std::vector<test::ErrorStats>& errors, const std::string& label) {
  expectAccuracy(errors, label);
  expectCovered(errors, label);
}

std::vector<test::ErrorStats> errorsOf(const std::vector<Measured>& results) {
  std::vector<test::ErrorStats> errors;
  for (const auto& r : results) errors.push_back(r.error);
  return errors;
}

TEST(Correspondence, PsvsMeetsTargets) {
  expectTargets(errorsOf(runPsvs({SeamShape::kPolyline, SeamStyle::kDarkLine}, false)), "psvs line polyline");
  expectTargets(errorsOf(runPsvs({SeamShape::kArc, SeamStyle::kDarkLine}, false)), "psvs line arc");
  // A row or two where the texture out-gradients the step are measured again next to the
  // seam (1.183 mm max before).
  expectTargets(errorsOf(runPsvs({SeamShape::kSquare, SeamStyle::kStepEdge}, false)), "psvs step square");
  // Canny breaks these step seams into pieces: the click bridges the gaps along the seam
  // (45.7 % covered before), the propagation re-seeds across the other copy's gaps (66.0 %)
  // and the ends are followed on the grey image into the band erased around the outline.
  expectTargets(errorsOf(runPsvs({SeamShape::kPolyline, SeamStyle::kStepEdge}, false)), "psvs step polyline");
  expectTargets(errorsOf(runPsvs({SeamShape::kArc, SeamStyle::kStepEdge}, false)), "psvs step arc");
}

// Canny finds no edge on the PSVS straight step seam's lower third in the clicked copy: it is
// followed there on the grey image, along the line through the last 12 crossings where the
// texture tilts the line through the last 6 (60.6 % covered before). Its top end forks into
// a 2 px side spur, which no longer takes the 6 px of seam beyond the fork with it.
TEST(Correspondence, PsvsStraightStepSeamMeetsTargets) {
  // A 2 px sideways jump over two rows is measured again on the seam (1.048 mm max before).
  expectTargets(errorsOf(runPsvs({SeamShape::kStraight, SeamStyle::kStepEdge}, false)), "psvs step straight");
}

// Erases the edge pixels within `radius` px of the copy's projection of the truth's samples
// [from, to) (fractions of the seam).
void eraseCopy(cv::Mat1b& edges, const PsvsModel& model, const SeamGroundTruth& truth, bool left_copy, double from,
               double to, int radius) {
  const auto n = static_cast<double>(truth.points.size());
  for (auto i = static_cast<size_t>(from * n); i < static_cast<size_t>(to * n); ++i) {
    const auto pixels = model.project(truth.points[i]);
    if (!pixels) continue;
    const Eigen::Vector2d pixel = left_copy ? pixels->left : pixels->right;
    cv::circle(edges, cv::Point(cvRound(pixel.x()), cvRound(pixel.y())), radius, cv::Scalar(0), cv::FILLED);
  }
}

// A fifth of the clicked copy's edge is gone above the click (as where the texture weakens
// the step below Canny's threshold): the seam's end is followed on the grey image into it,
// and the points there meet the accuracy targets. Without that the seam stops where its
// edge did.
TEST(Correspondence, StepSeamEndsAreFollowedOnTheGreyImage) {
  PsvsRunEdits edits;
  edits.edit_edges = [](cv::Mat1b& edges, const PsvsModel& model, const SeamGroundTruth& truth) {
    eraseCopy(edges, model, truth, false, 0.1, 0.3, 3);
  };
  const auto followed = runPsvs({SeamShape::kArc, SeamStyle::kStepEdge}, false, nullptr, edits);
  ASSERT_EQ(followed.size(), 1u);
  std::printf("followed on the grey image: %d px\n", followed[0].correspondence.followed_pixels);
  EXPECT_GT(followed[0].correspondence.followed_pixels, 10);
  expectAccuracy(errorsOf(followed), "psvs step arc, followed on the grey image");
  edits.options.follow_ends_px = 0;
  const auto as_picked = runPsvs({SeamShape::kArc, SeamStyle::kStepEdge}, false, nullptr, edits);
  ASSERT_EQ(as_picked.size(), 1u);
  EXPECT_EQ(as_picked[0].correspondence.followed_pixels, 0);
  std::printf("as picked: covers %.1f %%\n", 100 * as_picked[0].error.coverage);
  // Followed for 33 px, to a stretch where the texture weakens the step below 0.6 of the
  // seam's contrast: 89 % covered, from 64 % (77 % with the short line's gate alone).
  EXPECT_GE(followed[0].error.coverage, as_picked[0].error.coverage + 0.2);
}

// Three 9 px stretches of the other copy's edge are gone and there are only two seeds: the
// propagation is seeded again across each gap, from the offsets next to it.
TEST(Correspondence, PropagationCrossesGapsInTheOtherCopy) {
  PsvsRunEdits edits;
  edits.edit_edges = [](cv::Mat1b& edges, const PsvsModel& model, const SeamGroundTruth& truth) {
    for (double at : {0.3, 0.5, 0.7}) eraseCopy(edges, model, truth, true, at, at + 0.01, 4);
  };
  edits.options.max_seeds = 2;
  const auto results = runPsvs({SeamShape::kArc, SeamStyle::kStepEdge}, false, nullptr, edits);
  expectTargets(errorsOf(results), "psvs step arc, gaps in the other copy");
}

TEST(Correspondence, StereoMeetsTargets) {
  for (SeamShape shape : {SeamShape::kStraight, SeamShape::kArc, SeamShape::kSquare}) {
    expectTargets(runStereo(shape, SeamStyle::kDarkLine), "stereo line " + toString(shape));
  }
  // The loop is broken at one corner, where Canny runs on onto the texture: its weak end
  // samples are dropped (1.803 mm max before).
  expectTargets(runStereo(SeamShape::kSquare, SeamStyle::kStepEdge), "stereo step square");
  // The polyline's skeleton runs 5 px past one end into a darker patch of the texture (2 mm
  // off before such weak samples were dropped); the line 12 deg from the scanlines is
  // measured along the columns.
  expectTargets(runStereo(SeamShape::kPolyline, SeamStyle::kDarkLine), "stereo line polyline");
  expectTargets(runStereo(SeamShape::kStraight, SeamStyle::kDarkLine, 76.0), "stereo shallow line");
}

// Open step seams: Canny breaks them at the zig-zag's corners and where the texture weakens
// them; the click bridges the gaps (74.4 % of the polyline covered before), the ends are
// followed on the grey image (92.0 % of the arc). An unmatched sample's row crossing 5 px
// along the row, on the plate's outline, is put back on its pixel (1.620 mm max before).
TEST(Correspondence, StereoOpenStepSeamsMeetTargets) {
  expectTargets(runStereo(SeamShape::kPolyline, SeamStyle::kStepEdge), "stereo step polyline");
  expectTargets(runStereo(SeamShape::kArc, SeamStyle::kStepEdge), "stereo step arc");
  // Canny runs around a texture blob 8 px beside the straight seam for 7 rows: the detour is
  // taken along its chord (0.708 / 3.868 mm before).
  expectTargets(runStereo(SeamShape::kStraight, SeamStyle::kStepEdge), "stereo step straight");
}

// Two scenes of the sweep below (another texture, another plate placement) where a seed-1
// rule failed. The straight step seam's copy lost to the plate's outline, which runs beside
// it and matches on every row as well (153 mm RMS): the texture beside the matches now
// decides. The tilted dark square's far side is 5 px off its near side's offset: the
// propagation never reached it and a stale offset took a wrong crossing on the bottom side
// (2.9 mm RMS, 36 % covered).
TEST(Correspondence, StereoSeamsOnAnotherPlateMeetTargets) {
  const SceneVariant other_plate{3, 440.0, 30.0, -30.0, 35.0};
  expectTargets(runStereo(SeamShape::kStraight, SeamStyle::kStepEdge, {}, nullptr, other_plate),
                "stereo step straight, texture 3");
  const SceneVariant tilted_square{4, 380.0, 20.0, 110.0, 3.0};
  expectTargets(runStereo(SeamShape::kSquare, SeamStyle::kDarkLine, {}, nullptr, tilted_square),
                "stereo line square, texture 4");
}

// On texture 6 the T-junction's bar end was fitted from one side only and extrapolated a
// trend of its shallow measurements: 2.6 px off its neighbour's offset, 5.8 mm off the seam.
// A point whose offset jumps from its neighbours' more than a surface allows is dropped.
TEST(Correspondence, AnOffsetSpikeAtASeamsEndIsDropped) {
  const SceneVariant texture_6{6, {}, {}, {}, {}};
  expectTargets(errorsOf(runPsvs({SeamShape::kTJunction, SeamStyle::kDarkLine, 0, 0, texture_6}, false)),
                "psvs line tjunction, texture 6");
}

// A step seam's click picks up texture edges Canny joined to it: their samples have texture
// of one mean on both sides, and the band contrast 4-10 px out puts them off the seam
// (0.319 / 2.594 mm without it). The seam's coverage there (73 %) is still short of the target:
// Canny breaks this seam where the texture weakens it (docs/seam-to-path.md, Known limits).
TEST(Correspondence, TextureEdgesJoinedToAStepSeamAreOffTheSeam) {
  const SceneVariant texture_6{6, {}, {}, {}, {}};
  expectAccuracy(runStereo(SeamShape::kPolyline, SeamStyle::kStepEdge, {}, nullptr, texture_6),
                 "stereo step polyline, texture 6");
}

// Two cameras: a texture edge joined to a step seam has the darker plate's texture on both
// sides, so the side that should be the brighter plate is half a step too dark (or the darker
// side too bright). Stereo step polyline on texture 3, tilted 30 deg: 0.530 / 4.156 mm without
// the side levels. On texture 2 a hook at a corner: 0.522 / 4.125 mm without them, 0.221 /
// 1.504 mm with them but without the shallow crossings' rule below. Accuracy only: their
// coverage (87 and 95 %) is the edge detector's (see the sweep).
TEST(Correspondence, StepSeamSidesKeepThePlatesLevels) {
  const SceneVariant texture_3{3, 440.0, 30.0, -30.0, 35.0};
  expectAccuracy(runStereo(SeamShape::kPolyline, SeamStyle::kStepEdge, {}, nullptr, texture_3),
                 "stereo step polyline, texture 3");
  const SceneVariant texture_2{2, 360.0, 15.0, 60.0, -20.0};
  expectAccuracy(runStereo(SeamShape::kPolyline, SeamStyle::kStepEdge, {}, nullptr, texture_2),
                 "stereo step polyline, texture 2");
}

// A shallow step sample whose column crossing lies more than 1.5 px from its edge pixel, with
// no match to confirm it, found another feature in the window (a texture edge 5.5 px down the
// column at the end of a step arc): it is dropped. Stereo step arc on texture 6: 0.209 /
// 2.299 mm when such a crossing is kept, the PSVS one 0.226 / 2.195 mm. Accuracy only (90 and
// 89 % covered).
TEST(Correspondence, AShallowStepCrossingFarFromItsPixelIsDropped) {
  const SceneVariant texture_6{6, {}, {}, {}, {}};
  expectAccuracy(runStereo(SeamShape::kArc, SeamStyle::kStepEdge, {}, nullptr, texture_6),
                 "stereo step arc, texture 6");
  PsvsCase psvs_arc{SeamShape::kArc, SeamStyle::kStepEdge};
  psvs_arc.variant = texture_6;
  expectAccuracy(errorsOf(runPsvs(psvs_arc, false)), "psvs step arc, texture 6");
}

// A dark line's last segment 5-10 deg from the rows has no row crossing, and in a complex
// image beside steep matches no column measurement either: beyond 25 px from the last
// measurement it was dropped (PSVS polyline on texture 5, 79.9 % covered). Its free end is
// matched along the row as a point feature, and the fit interpolates up to it.
TEST(Correspondence, ALinesFreeEndBeyondTheFitsReachIsMatched) {
  PsvsCase polyline{SeamShape::kPolyline, SeamStyle::kDarkLine};
  polyline.variant = {5, 420.0, 10.0, 0.0, -45.0};
  const auto results = runPsvs(polyline, false);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_GE(results[0].correspondence.matched_line_ends, 1);
  expectTargets(errorsOf(results), "psvs line polyline, texture 5");
}

// Across a gap the offset's trend exceeds the fit's 2 px start gate: the measurements on
// the gap's far side were taken for outliers (the PSVS arc of texture 7: 80 px within 4 deg
// of the rows, then 3 measurements 3.7 px off the others, 5.690 mm max and 70 % covered),
// and so was a line end matched 54 px past a corner (the stereo polyline of texture 7: 3.979
// mm). The gate's floor grows with the window's reach, 0.05 px per px. These two scenes were
// in the held-out sweep before session 13 used them here (docs/performance.md).
TEST(Correspondence, AGapsFarSideKeepsItsMeasurements) {
  const SceneVariant texture_7{7, 350.0, 25.0, 150.0, 60.0};
  PsvsCase arc{SeamShape::kArc, SeamStyle::kDarkLine};
  arc.variant = texture_7;
  expectTargets(errorsOf(runPsvs(arc, false)), "psvs line arc, texture 7");
  std::vector<SeamCorrespondence> correspondences;
  expectTargets(runStereo(SeamShape::kPolyline, SeamStyle::kDarkLine, {}, &correspondences, texture_7),
                "stereo line polyline, texture 7");
  ASSERT_EQ(correspondences.size(), 1u);
  EXPECT_GE(correspondences[0].matched_line_ends, 1);
}

// A line's matched end 70 px past a corner, 3.9 px of offset from the measurements beyond
// it (the plate's trend, 0.05 px per px): the fit's start gate took it for an outlier, and
// the plane through the remaining measurements, all on one straight stretch, was not
// determined across it: the PSVS polyline of texture 16 was 73.4 / 209.1 mm, its arc 10.3
// / 37.2 mm, with no error. A matched end now starts in the fit, and the fit's model comes
// from the measurements it starts from. (Found by the first run of the fresh sweep.)
TEST(Correspondence, AMatchedLineEndKeepsTheFitDetermined) {
  const SceneVariant texture_16{16, 370.0, 18.0, 135.0, -35.0};
  for (const SeamShape shape : {SeamShape::kPolyline, SeamShape::kArc}) {
    PsvsCase line{shape, SeamStyle::kDarkLine};
    line.variant = texture_16;
    expectTargets(errorsOf(runPsvs(line, false)), "psvs line " + toString(shape) + ", texture 16");
  }
}

// Past an open polyline's last measurement, a fit along the line of those measurements
// knows nothing of the offset's change across it: points more than 4 px across are not
// output. PSVS step square on texture 4 (its loop broken at a corner): 1.372 / 3.568 mm
// with them; PSVS step polyline on texture 3: 0.506 / 1.464 mm. Accuracy only (29 and 43 %
// covered, the edge detector's).
TEST(Correspondence, NoExtrapolationAcrossTheLastMeasurementsLine) {
  PsvsCase square{SeamShape::kSquare, SeamStyle::kStepEdge};
  square.variant = {4, 380.0, 20.0, 110.0, 3.0};
  expectAccuracy(errorsOf(runPsvs(square, false)), "psvs step square, texture 4");
  PsvsCase polyline{SeamShape::kPolyline, SeamStyle::kStepEdge};
  polyline.variant = {3, 440.0, 30.0, -30.0, 35.0};
  expectAccuracy(errorsOf(runPsvs(polyline, false)), "psvs step polyline, texture 3");
}

// Where the texture weakens a step seam beyond its edge's end, a single crossing's contrast
// falls to 0.2-0.5 of the end's and rises again a few rows on; the trace on the grey image
// judges the mean along 7 px of the seam. Development sweep: the straight seam of texture 3
// was covered 93.7 %, the arc of texture 4 94.2 %.
TEST(Correspondence, AWeakStretchOfAStepIsFollowedOnItsMeanContrast) {
  PsvsCase straight{SeamShape::kStraight, SeamStyle::kStepEdge};
  straight.variant = {3, 440.0, 30.0, -30.0, 35.0};
  expectTargets(errorsOf(runPsvs(straight, false)), "psvs step straight, texture 3");
  PsvsCase arc{SeamShape::kArc, SeamStyle::kStepEdge};
  arc.variant = {4, 380.0, 20.0, 110.0, 3.0};
  expectTargets(errorsOf(runPsvs(arc, false)), "psvs step arc, texture 4");
}

// Where the texture weakens a step for a few rows inside the picked edge, a steep sample
// below half the seam's contrast stays on the seam when its neighbours' mean contrast is
// above it and it lies on their line. Fresh sweep: the PSVS step straight of texture 16 lost
// rows 243-249 that way (94.3 % covered); development: that of texture 5, 89.5 %.
TEST(Correspondence, AWeakSampleOnItsNeighboursLineStaysOnTheSeam) {
  PsvsCase texture16{SeamShape::kStraight, SeamStyle::kStepEdge};
  texture16.variant = {16, 370.0, 18.0, 135.0, -35.0};
  expectTargets(errorsOf(runPsvs(texture16, false)), "psvs step straight, texture 16");
  PsvsCase texture5{SeamShape::kStraight, SeamStyle::kStepEdge};
  texture5.variant = {5, 420.0, 10.0, 0.0, -45.0};
  const auto errors = errorsOf(runPsvs(texture5, false));
  expectAccuracy(errors, "psvs step straight, texture 5");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_GE(errors[0].coverage, 0.93);
}

// A T-junction's bar within the rows' unmeasured angle (the plate turned 5 deg) has no
// measurement of its own; its line ends are anchored from the stem's offset at the
// junction and the bar is interpolated between them. Fresh sweep, texture 20: the bar was
// dropped whole (45.4 % covered). Development sweep, texture 4: its bar's last sample is a
// faint tail off the seam; the end's search along the row starts at the last sample on the
// seam (from the tail's end it took an end 4.8 px of offset from the stem's: 0.365 / 0.958 mm).
TEST(Correspondence, ABarWithoutMeasurementsIsAnchoredFromTheStem) {
  PsvsCase texture20{SeamShape::kTJunction, SeamStyle::kDarkLine};
  texture20.variant = {20, 380.0, 28.0, -170.0, -5.0};
  expectTargets(errorsOf(runPsvs(texture20, false)), "psvs line tjunction, texture 20");
  PsvsCase texture4{SeamShape::kTJunction, SeamStyle::kDarkLine};
  texture4.variant = {4, 380.0, 20.0, 110.0, 3.0};
  expectTargets(errorsOf(runPsvs(texture4, false)), "psvs line tjunction, texture 4");
}

// A trace on the grey image that bends by more than a seam does (20 deg between long lines 12
// crossings apart) has left the seam, mostly for the plate's outline the seam's end meets;
// it is cut back before the bend. Unseen sweep: the PSVS step arc of texture 24 was 1.98 mm
// off at its end; the stereo step arc of texture 22 (TheMatchesFollowOneContinuousTrack)
// ran 80 px along the outline (29.7 mm) once the contrast was judged along the seam.
TEST(Correspondence, ATraceThatBendsOffTheSeamIsCutBack) {
  PsvsCase arc{SeamShape::kArc, SeamStyle::kStepEdge};
  arc.variant = {24, 385.0, 9.0, -120.0, 65.0};
  expectAccuracy(errorsOf(runPsvs(arc, false)), "psvs step arc, texture 24");
}

// Where Canny keeps one side of a step polyline or square and loses the next, the trace turns
// at the corner onto the next side (session 16): held-out stereo step polyline of texture 11,
// 57.6 -> 99.6 % covered; PSVS step square of texture 10, 76.7 -> 99.3 %. Straight on past a
// corner lies the outer plate; past a straight seam's end on the plate's outline, the
// background: the straight seam of texture 24 is not turned along the outline (it was, 45 mm
// off, without that check).
TEST(Correspondence, ATraceTurnsAtACornerOfTheStepButNotOntoTheOutline) {
  const SceneVariant texture11{11, 430.0, 28.0, 90.0, 15.0};
  expectTargets(runStereo(SeamShape::kPolyline, SeamStyle::kStepEdge, {}, nullptr, texture11),
                "stereo step polyline, texture 11");
  PsvsCase square{SeamShape::kSquare, SeamStyle::kStepEdge};
  square.variant = {10, 370.0, 12.0, -150.0, -30.0};
  const auto turned = runPsvs(square, false);
  expectTargets(errorsOf(turned), "psvs step square, texture 10");
  // The rows a turn follows count against follow_ends_px: with 10, no turn (11 crossings at
  // least) fits, and the trace stops before it; nothing is followed (33 px when each turn
  // had a budget of its own).
  PsvsRunEdits short_follow;
  short_follow.options.follow_ends_px = 10;
  const auto unturned = runPsvs(square, false, nullptr, short_follow);
  ASSERT_EQ(turned.size(), 1u);
  ASSERT_EQ(unturned.size(), 1u);
  std::printf("followed %d px, %d px with follow_ends_px 10 (covers %.1f %%)\n",
              turned[0].correspondence.followed_pixels, unturned[0].correspondence.followed_pixels,
              100 * unturned[0].error.coverage);
  EXPECT_EQ(unturned[0].correspondence.followed_pixels, 0);
  EXPECT_LT(unturned[0].error.coverage, 0.9);
  const SceneVariant texture24{24, 385.0, 9.0, -120.0, 65.0};
  expectTargets(runStereo(SeamShape::kStraight, SeamStyle::kStepEdge, {}, nullptr, texture24),
                "stereo step straight, texture 24");
  PsvsCase straight{SeamShape::kStraight, SeamStyle::kStepEdge};
  straight.variant = texture24;
  expectTargets(errorsOf(runPsvs(straight, false)), "psvs step straight, texture 24");
}

// A weak stretch where the trace stops is bridged by the path of most contrast over the next
// 24 px when both its halves keep the seam's contrast and levels (session 16): the PSVS step
// polyline of texture 3, 43.3 -> 97.2 % covered, and of texture 25, 61.1 -> 98.1 %.
// A texture spur the bridges reach is not output.
TEST(Correspondence, AWeakStretchOfAStepIsBridgedAlongItsStrongestPath) {
  PsvsCase texture3{SeamShape::kPolyline, SeamStyle::kStepEdge};
  texture3.variant = {3, 440.0, 30.0, -30.0, 35.0};
  expectTargets(errorsOf(runPsvs(texture3, false)), "psvs step polyline, texture 3");
  PsvsCase texture25{SeamShape::kPolyline, SeamStyle::kStepEdge};
  texture25.variant = {25, 415.0, 26.0, 30.0, -25.0};
  expectTargets(errorsOf(runPsvs(texture25, false)), "psvs step polyline, texture 25");
  // With the bridges, the stereo step square of texture 2 kept 2 points of a 109-px texture
  // spur, 16.6 mm off; a polyline that outputs under a tenth of its pixels is dropped (the
  // square still misses the 1 mm target: 2.0 mm at a broken corner).
  const SceneVariant texture2{2, 360.0, 15.0, 60.0, -20.0};
  const auto square = runStereo(SeamShape::kSquare, SeamStyle::kStepEdge, {}, nullptr, texture2);
  ASSERT_EQ(square.size(), 1u);
  EXPECT_LT(square[0].max, 2.5) << "stereo step square, texture 2";
  EXPECT_GE(square[0].coverage, kMinCoverage) << "stereo step square, texture 2";
}

// The other view's pixels along a polyline are chosen as one continuous track (chooseTrack),
// not each nearest the last few measurements. On texture 22 of the unseen sweep a greedy
// choice took the plate's outline where it crossed the rows at the polyline's start and
// stayed on it along the whole side (67.7 / 121.0 mm), and took another edge 19 px of offset
// away where the copy's edge ended on the arc (7.3 / 25.8 mm). The arc still misses the 1 mm
// target (1.8 mm, where its copy's edge ends), and both miss the coverage (Canny breaks them).
TEST(Correspondence, TheMatchesFollowOneContinuousTrack) {
  const SceneVariant texture22{22, 365.0, 16.0, 160.0, -55.0};
  expectAccuracy(runStereo(SeamShape::kPolyline, SeamStyle::kStepEdge, {}, nullptr, texture22),
                 "stereo step polyline, texture 22");
  const auto arc = runStereo(SeamShape::kArc, SeamStyle::kStepEdge, {}, nullptr, texture22);
  ASSERT_EQ(arc.size(), 1u);
  std::printf("stereo step arc, texture 22: %zu points, rms %.3f mm, max %.3f mm\n", arc[0].count, arc[0].rms,
              arc[0].max);
  EXPECT_LE(arc[0].rms, kMaxRmsMm);
  EXPECT_LE(arc[0].max, 2.0);
}

// A stretch with no measurement of its own between measurements (a PSVS square's
// near-horizontal side, measured only at its corners) takes the longer windows when they
// agree with each other, not only when they agree with the short window: the short window's
// measurements sit at the gap's ends, whose texture error is correlated, so its standard
// error is far too small; nor do the windows shorter than the gap. Unseen sweep: the square
// of texture 25 was 0.486 / 1.042 mm, 89.9 % covered, the arc of texture 22 (its top 45
// samples without a measurement) 0.363 / 1.146 mm, 89.5 %.
TEST(Correspondence, AGapTakesTheLongerWindows) {
  PsvsCase square{SeamShape::kSquare, SeamStyle::kDarkLine};
  square.variant = {25, 415.0, 26.0, 30.0, -25.0};
  PsvsCase arc{SeamShape::kArc, SeamStyle::kDarkLine};
  arc.variant = {22, 365.0, 16.0, 160.0, -55.0};
  for (const auto& [c, label] :
       {std::pair{square, "psvs line square, texture 25"}, std::pair{arc, "psvs line arc, texture 22"}}) {
    const auto errors = errorsOf(runPsvs(c, false));
    expectAccuracy(errors, label);
    expectCovered(errors, label);
  }
}

size_t directlyMeasured(const SeamCorrespondence& correspondence) {
  size_t direct = 0;
  for (const auto& polyline : correspondence.polylines)
    for (const auto& point : polyline) direct += point.interpolated ? 0 : 1;
  return direct;
}

// A straight seam about 12 deg from the scanlines (turned by 76 deg on the tilted plate) has
// no row crossing to measure; it is measured along the columns instead (the other copy's
// rows fitted over 17 columns, solved for the epipolar row). A dark line: nearly every point
// measured directly, not interpolated. A step edge there: the plate's texture moves the
// edge's row by up to +-0.7 px from column to column, too ragged to fit, and the seam is
// refused with a message rather than extrapolated from the few points that fit.
TEST(Correspondence, StereoSeamNearTheScanlinesIsMeasuredAlongTheColumnsOrRefused) {
  std::vector<SeamCorrespondence> correspondences;
  const auto errors = runStereo(SeamShape::kStraight, SeamStyle::kDarkLine, 76.0, &correspondences);
  ASSERT_EQ(correspondences.size(), 1u);
  const size_t direct = directlyMeasured(correspondences.front());
  std::printf("stereo shallow line: %zu of %zu points measured directly\n", direct,
              correspondences.front().pointCount());
  EXPECT_GE(static_cast<double>(direct), 0.8 * static_cast<double>(correspondences.front().pointCount()));

  SynthesisOptions options;
  options.rig = SynthRig::kStereo;
  options.scene.shape = SeamShape::kStraight;
  options.scene.style = SeamStyle::kStepEdge;
  options.scene.spin_deg = 76.0;
  const SynthesizedScene scene = synthesize(options);
  const StereoRectifier rectifier(*scene.stereo);
  auto pair = rectifier.rectify(toGrey8(scene.left), toGrey8(scene.right));
  ASSERT_TRUE(pair) << pair.message();
  cv::Mat1b left_edges = test::edgesForStyle(pair->left, SeamStyle::kStepEdge);
  std::vector<cv::Point2d> outline;  // erased, as the user does (see runStereo)
  for (const auto& point : test::plateOutline(scene.scene)) {
    const Eigen::Vector2d pixel = scene.stereo->left.project(point);
    outline.push_back(rectifier.rectifiedFromLeft({pixel.x(), pixel.y()}));
  }
  test::eraseNear(left_edges, outline, 3);
  const cv::Mat1b right_edges = test::edgesForStyle(pair->right, SeamStyle::kStepEdge);
  const auto& truth = scene.ground_truth.seams.front();
  const Eigen::Vector2d click = scene.stereo->left.project(truth.points[truth.points.size() / 2]);
  const auto seam = test::componentNear(left_edges, rectifier.rectifiedFromLeft({click.x(), click.y()}));
  const auto refused = correspondSeam({pair->left, pair->right, left_edges, right_edges}, seam,
                                      RectifiedStereoGeometry(rectifier.rectification()));
  ASSERT_FALSE(refused);
  EXPECT_THAT(refused.message(), HasSubstr("no reliable correspondence"));
}

// Bar and stem are one edge: a click on either gives both branches, measured against both
// seams. The bar runs 8 deg from the scanlines: in a PSVS complex image it is measured along
// the columns where no steep measurement reaches (docs/seam-to-path.md), and both seams
// are covered. It meets the targets since the local fit's window grows where longer fits
// agree (0.352 / 1.231 mm before).
TEST(Correspondence, PsvsTJunctionCoversBarAndStem) {
  const auto tjunction = runPsvs({SeamShape::kTJunction, SeamStyle::kDarkLine}, false);
  expectTargets(errorsOf(tjunction), "psvs line tjunction");
  SynthesisOptions options;
  options.rig = SynthRig::kPsvs;
  options.scene.shape = SeamShape::kTJunction;
  const SynthesizedScene scene = synthesize(options);
  ASSERT_FALSE(tjunction.empty());
  for (const auto& result : tjunction) {
    for (const auto& seam : scene.ground_truth.seams) {
      const double coverage = test::coverageOf(seam, result.points);
      std::printf("psvs line tjunction: seam %d covered %.0f %%\n", seam.id, 100 * coverage);
      EXPECT_GE(coverage, 0.9) << "seam " << seam.id;
    }
  }
}

// A rectified pair, f = 1000 px, principal point (cx, cy), b = 80 mm, no rotation.
RectifiedStereoGeometry rectifiedPair(double cx, double cy) {
  StereoRectification rectification;
  rectification.P1 = (cv::Mat_<double>(3, 4) << 1000, 0, cx, 0, 0, 1000, cy, 0, 0, 0, 1, 0);
  rectification.P2 = (cv::Mat_<double>(3, 4) << 1000, 0, cx, -80000, 0, 1000, cy, 0, 0, 0, 1, 0);
  rectification.R1 = cv::Mat::eye(3, 3, CV_64F);
  return RectifiedStereoGeometry(rectification);
}

// Darkens row v of `grey` by a line 3 px wide centred at u = centre (110 grey levels where
// it covers a whole pixel, box-filtered: the share of each pixel it covers).
void drawDarkLineRow(cv::Mat1f& grey, int v, double centre) {
  for (int u = static_cast<int>(centre) - 4; u <= static_cast<int>(centre) + 4; ++u) {
    const double covered = std::max(0.0, std::min(u + 0.5, centre + 1.5) - std::max(u - 0.5, centre - 1.5));
    grey(v, u) -= static_cast<float>(110 * covered);
  }
}

// A rectified pair with one dark line 3 px wide in each view: in the reference view at
// u = 250 + 0.05 (v - 250), in the other at that plus `offset(v)`, over rows 40..460, each
// view on its own smooth random texture (RMS 15 grey levels, as a PSVS copy lies on the
// other copy's texture). Returns the RMS of the fitted offset against offset(v), px.
double fittedOffsetError(const std::function<double(double)>& offset, const CorrespondenceOptions& options) {
  const cv::Size size(500, 500);
  auto centre = [](double v) { return 250 + 0.05 * (v - 250); };
  auto render = [&](int seed, const std::function<double(double)>& line_centre, cv::Mat1b& edges) {
    cv::Mat1f texture(size);
    cv::RNG rng(static_cast<uint64_t>(seed));
    rng.fill(texture, cv::RNG::NORMAL, 0, 1);
    cv::GaussianBlur(texture, texture, {0, 0}, 2.0);
    cv::Scalar mean, deviation;
    cv::meanStdDev(texture, mean, deviation);
    cv::Mat1f grey = 150 + (texture - mean[0]) * (15 / deviation[0]);
    edges = cv::Mat1b::zeros(size);
    for (int v = 40; v <= 460; ++v) {
      const double c = line_centre(v);
      drawDarkLineRow(grey, v, c);
      edges(v, static_cast<int>(std::lround(c))) = 255;
    }
    return grey;
  };
  cv::Mat1b reference_edges, other_edges;
  const cv::Mat1f reference_grey = render(1, centre, reference_edges);
  const cv::Mat1f other_grey = render(
      2, [&](double v) { return centre(v) + offset(v); }, other_edges);
  std::vector<cv::Point> seam;
  for (int v = 40; v <= 460; ++v) seam.emplace_back(static_cast<int>(std::lround(centre(v))), v);
  const RectifiedStereoGeometry geometry = rectifiedPair(250, 250);
  const auto result =
      correspondSeam({reference_grey, other_grey, reference_edges, other_edges}, seam, geometry, options);
  if (!result) {
    ADD_FAILURE() << result.message();
    return 1e9;
  }
  double sum_squared = 0;
  size_t count = 0;
  for (const auto& polyline : result->polylines) {
    for (const auto& point : polyline) {
      const double error = point.offset - offset(point.reference.y);
      sum_squared += error * error;
      ++count;
    }
  }
  EXPECT_GT(count, 400u);
  return std::sqrt(sum_squared / static_cast<double>(count));
}

// The local fit's window grows while the longer fits agree with the shorter ones: on a
// planar seam (an affine offset) the texture's error averages out over more points. On a
// curved one (the offset's second derivative 1.6e-3 px per row^2: a seam around a 100 mm
// pipe at 400 mm) the growth stops long before the longest window's 2 px of bias, but not
// before some of it shows: 0.093 px against the short window's 0.060 (with intervals of
// 2 sigma 0.071, but then the weld scene's straight seam keeps its 0.29 mm; with 3 sigma
// 0.121). The bound is the accuracy budget: 0.1 px is 0.2 mm of depth at 400 mm.
TEST(Correspondence, LongerFitWindowsAverageTheTextureButNotACurvedOffset) {
  CorrespondenceOptions short_only;
  short_only.fit_max_half_window = short_only.fit_half_window;
  CorrespondenceOptions long_only;
  long_only.fit_half_window = long_only.fit_max_half_window;

  const auto planar = [](double v) { return -80 + 0.01 * (v - 250); };
  const double planar_short = fittedOffsetError(planar, short_only);
  const double planar_grown = fittedOffsetError(planar, {});
  std::printf("planar seam: offset RMS %.4f px with the short window, %.4f px grown\n", planar_short, planar_grown);
  EXPECT_LT(planar_grown, 0.7 * planar_short);

  const auto curved = [](double v) { return -80 + 8e-4 * (v - 250) * (v - 250); };
  const double curved_short = fittedOffsetError(curved, short_only);
  const double curved_grown = fittedOffsetError(curved, {});
  const double curved_long = fittedOffsetError(curved, long_only);
  std::printf("curved seam: offset RMS %.4f px short, %.4f px grown, %.4f px with the longest window only\n",
              curved_short, curved_grown, curved_long);
  EXPECT_GT(curved_long, 0.5);  // the bias the growth must avoid
  EXPECT_LT(curved_grown, 0.1);
}

// An unmatched crossing far beside its matched neighbours (here one row of the reference
// line drawn 1.5 px to the side, and the other view's edge missing on that row, so nothing
// confirms it) takes the position between them; its edge pixel agrees with them.
TEST(Correspondence, UnmatchedCrossingBesideItsNeighboursTakesTheirLine) {
  const cv::Size size(400, 300);
  auto render = [&](double base, double shifted_row_offset, cv::Mat1b& edges) {
    cv::Mat1f grey(size, 150.0f);
    edges = cv::Mat1b::zeros(size);
    for (int v = 50; v <= 250; ++v) {
      const double c = base + 0.1 * (v - 50);
      drawDarkLineRow(grey, v, c + (v == 150 ? shifted_row_offset : 0.0));
      edges(v, static_cast<int>(std::lround(c))) = 255;
    }
    return grey;
  };
  cv::Mat1b reference_edges, other_edges;
  const cv::Mat1f reference_grey = render(250, 1.5, reference_edges);
  const cv::Mat1f other_grey = render(170, 0.0, other_edges);
  other_edges.row(150).setTo(0);
  std::vector<cv::Point> seam;
  for (int v = 50; v <= 250; ++v) seam.emplace_back(static_cast<int>(std::lround(250 + 0.1 * (v - 50))), v);
  const RectifiedStereoGeometry geometry = rectifiedPair(200, 150);
  const auto result = correspondSeam({reference_grey, other_grey, reference_edges, other_edges}, seam, geometry);
  ASSERT_TRUE(result) << result.message();
  bool found = false;
  for (const auto& polyline : result->polylines) {
    for (const auto& point : polyline) {
      if (std::lround(point.reference.y) != 150) continue;
      found = true;
      EXPECT_TRUE(point.interpolated);
      EXPECT_NEAR(point.reference.x, 260.0, 0.1);  // on the line, not 1.5 px beside it
      EXPECT_NEAR(point.offset, -80.0, 0.05);
    }
  }
  EXPECT_TRUE(found);
}

// The picked edge leaves the seam for 7 rows and runs around a blob 8 px beside it (as Canny
// does where the texture weakens a step): the seam is taken along the chord, and every row
// of the detour is measured on the line.
TEST(Correspondence, ADetourOfThePickedEdgeIsTakenAlongItsChord) {
  const cv::Size size(400, 300);
  auto render = [&](double base, cv::Mat1b& edges) {
    cv::Mat1f grey(size, 150.0f);
    edges = cv::Mat1b::zeros(size);
    for (int v = 50; v <= 250; ++v) {
      const double c = base + 0.1 * (v - 50);
      drawDarkLineRow(grey, v, c);
      edges(v, static_cast<int>(std::lround(c))) = 255;
    }
    return grey;
  };
  cv::Mat1b reference_edges, other_edges;
  const cv::Mat1f reference_grey = render(250, reference_edges);
  const cv::Mat1f other_grey = render(170, other_edges);
  auto column = [](int v) { return static_cast<int>(std::lround(250 + 0.1 * (v - 50))); };
  std::vector<cv::Point> seam;
  for (int v = 50; v <= 140; ++v) seam.emplace_back(column(v), v);
  // Around the blob: 8 px to the left along row 140, down its side, back along row 147.
  for (int x = column(140) - 1; x >= column(140) - 8; --x) seam.emplace_back(x, 140);
  for (int v = 141; v <= 146; ++v) seam.emplace_back(column(140) - 8, v);
  for (int x = column(140) - 8; x <= column(147); ++x) seam.emplace_back(x, 147);
  for (int v = 147; v <= 250; ++v) seam.emplace_back(column(v), v);
  std::sort(seam.begin(), seam.end(), [](cv::Point a, cv::Point b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  seam.erase(std::unique(seam.begin(), seam.end()), seam.end());
  const RectifiedStereoGeometry geometry = rectifiedPair(200, 150);
  const auto result = correspondSeam({reference_grey, other_grey, reference_edges, other_edges}, seam, geometry);
  ASSERT_TRUE(result) << result.message();
  std::set<int> rows;
  for (const auto& polyline : result->polylines) {
    for (const auto& point : polyline) {
      const double line = 250 + 0.1 * (point.reference.y - 50);
      EXPECT_NEAR(point.reference.x, line, 0.1) << "row " << point.reference.y;
      EXPECT_NEAR(point.offset, -80.0, 0.05) << "row " << point.reference.y;
      rows.insert(static_cast<int>(std::lround(point.reference.y)));
    }
  }
  for (int v = 138; v <= 149; ++v) EXPECT_TRUE(rows.count(v)) << "row " << v << " has no point";
}

// Cases that do not yet meet the targets (issue 3 stays open for them; the numbers are in
// docs/performance.md). Run with --gtest_also_run_disabled_tests.
TEST(Correspondence, DISABLED_PsvsKnownGaps) {
  expectTargets(errorsOf(runPsvs({SeamShape::kSquare, SeamStyle::kDarkLine}, false)), "psvs line square");
}

// Scenes the thresholds were not tuned on (issue 3: "independent scenes of this kind"):
// other textures, the plate elsewhere in 350-450 mm, tilted and the shapes turned otherwise.
// Every seam shape and style on both rigs; prints one line a seam and the number that meet
// the targets. A measurement (docs/performance.md, "Session 12"), not a gate: run with
// --gtest_also_run_disabled_tests.
void sweepScenes(const std::vector<SceneVariant>& variants, const char* tag) {
  const std::vector<std::pair<SeamShape, SeamStyle>> cases = {
      {SeamShape::kStraight, SeamStyle::kDarkLine},  {SeamShape::kArc, SeamStyle::kDarkLine},
      {SeamShape::kPolyline, SeamStyle::kDarkLine},  {SeamShape::kSquare, SeamStyle::kDarkLine},
      {SeamShape::kStraight, SeamStyle::kStepEdge},  {SeamShape::kArc, SeamStyle::kStepEdge},
      {SeamShape::kPolyline, SeamStyle::kStepEdge},  {SeamShape::kSquare, SeamStyle::kStepEdge},
      {SeamShape::kTJunction, SeamStyle::kDarkLine},
  };
  int met = 0, total = 0;
  auto report = [&](const std::string& label, const std::vector<test::ErrorStats>& errors) {
    for (const auto& e : errors) {
      const bool ok = e.count > kMinPoints && e.rms <= kMaxRmsMm && e.max <= kMaxErrorMm && e.coverage >= kMinCoverage;
      met += ok ? 1 : 0;
      ++total;
      std::printf("%s %-32s %4zu points, rms %.3f mm, max %.3f mm, covers %5.1f %% %s\n", tag, label.c_str(), e.count,
                  e.rms, e.max, 100 * e.coverage, ok ? "" : "MISSED");
    }
    if (errors.empty()) {
      ++total;
      std::printf("%s %-32s no result MISSED\n", tag, label.c_str());
    }
  };
  for (const auto& variant : variants) {
    for (const auto& [shape, style] : cases) {
      const std::string name =
          "seed " + std::to_string(variant.texture_seed) + " " + toString(style) + " " + toString(shape);
      report("psvs " + name, errorsOf(runPsvs({shape, style, 0, 0, variant}, false)));
      if (shape != SeamShape::kTJunction) report("stereo " + name, runStereo(shape, style, {}, nullptr, variant));
    }
  }
  std::printf("%s: %d of %d seams meet the targets\n", tag, met, total);
  EXPECT_EQ(met, total);
}

// Seeds 2-6: the scenes session 12's rules were developed on.
TEST(Correspondence, DISABLED_IndependentScenesSweep) {
  sweepScenes({{2, 360.0, 15.0, 60.0, -20.0},
               {3, 440.0, 30.0, -30.0, 35.0},
               {4, 380.0, 20.0, 110.0, 3.0},
               {5, 420.0, 10.0, 0.0, -45.0},
               {6, {}, {}, {}, {}}},
              "sweep");
}

// Seeds 7-11: held out while session 12's rules were developed; session 13 also checked its
// rules' thresholds on them and made two of them a test (AGapsFarSideKeepsItsMeasurements).
// No longer held out: DISABLED_FreshScenesSweep is.
TEST(Correspondence, DISABLED_HeldOutScenesSweep) {
  sweepScenes({{7, 350.0, 25.0, 150.0, 60.0},
               {8, 450.0, 20.0, -80.0, -10.0},
               {9, 400.0, 35.0, 45.0, 20.0},
               {10, 370.0, 12.0, -150.0, -30.0},
               {11, 430.0, 28.0, 90.0, 15.0}},
              "held-out");
}

// Seeds 16-20: first run at 45612a6, after session 13's rules were final and not looked at
// before: 47 of 90. That run found the garbage AMatchedLineEndKeepsTheFitDetermined fixes,
// so later figures of this set are no longer of unseen scenes (docs/performance.md).
TEST(Correspondence, DISABLED_FreshScenesSweep) {
  sweepScenes({{16, 370.0, 18.0, 135.0, -35.0},
               {17, 420.0, 24.0, -100.0, 50.0},
               {18, 395.0, 12.0, 20.0, -70.0},
               {19, 440.0, 20.0, 70.0, 25.0},
               {20, 380.0, 28.0, -170.0, -5.0}},
              "fresh");
}

// Seeds 21-25: chosen at the start of session 14 and run first before any change of that
// session (docs/performance.md, "Session 14").
TEST(Correspondence, DISABLED_UnseenScenesSweep) {
  sweepScenes({{21, 405.0, 22.0, -45.0, 10.0},
               {22, 365.0, 16.0, 160.0, -55.0},
               {23, 445.0, 31.0, 100.0, 40.0},
               {24, 385.0, 9.0, -120.0, 65.0},
               {25, 415.0, 26.0, 30.0, -25.0}},
              "unseen");
}

// The propagation grid is reused on a thread and cleared cell by cell: a correspondence run
// after another one (a different seam, a different image) must give what it gives on a
// thread that never ran one.
TEST(Correspondence, ScratchReusedOnAThreadLeavesNoTrace) {
  auto run = [](SeamShape shape) {
    SynthesisOptions options;
    options.scene.shape = shape;
    const SynthesizedScene scene = synthesize(options);
    const cv::Mat grey8 = toGrey8(scene.complex);
    const cv::Mat1b edges = test::edgesForStyle(grey8, SeamStyle::kDarkLine);
    const PsvsMatchGeometry geometry(*scene.psvs);
    const auto& truth = scene.ground_truth.seams.front();
    const auto click = geometry.model().project(truth.points[truth.points.size() / 2])->right;
    return correspondSeam({grey8, grey8, edges, edges}, test::componentNear(edges, {click.x(), click.y()}), geometry);
  };
  Result<SeamCorrespondence> fresh = Status::error("not run");
  std::thread([&] { fresh = run(SeamShape::kArc); }).join();
  ASSERT_TRUE(run(SeamShape::kPolyline));
  const auto reused = run(SeamShape::kArc);
  ASSERT_TRUE(fresh) << fresh.message();
  ASSERT_TRUE(reused) << reused.message();
  EXPECT_EQ(reused->other_pixels, fresh->other_pixels);
  ASSERT_EQ(reused->pointCount(), fresh->pointCount());
  for (size_t k = 0; k < fresh->polylines.size(); ++k) {
    for (size_t i = 0; i < fresh->polylines[k].size(); ++i) {
      EXPECT_EQ(reused->polylines[k][i].other, fresh->polylines[k][i].other);
    }
  }
}

TEST(Correspondence, ErrorsAreReported) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kStraight;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey8 = toGrey8(scene.complex);
  const cv::Mat1b edges = test::edgesForStyle(grey8, SeamStyle::kDarkLine);
  const PsvsMatchGeometry geometry(*scene.psvs);
  CorrespondenceOptions bad;
  bad.max_seeds = 1;
  EXPECT_THAT(correspondSeam({grey8, grey8, edges, edges}, {{10, 10}}, geometry, bad).message(),
              HasSubstr("max seeds"));
  EXPECT_THAT(correspondSeam({grey8, grey8, edges, edges}, {}, geometry).message(), HasSubstr("no pixels"));
  EXPECT_THAT(correspondSeam({grey8, grey8, edges, edges}, {{600, 10}}, geometry).message(),
              HasSubstr("off the image"));
  cv::Mat small = grey8(cv::Rect(0, 0, 100, 100)).clone();
  EXPECT_THAT(correspondSeam({grey8, small, edges, edges}, {{10, 10}}, geometry).message(), HasSubstr("sizes differ"));
  // A seam with no copy: an empty other-view edge image.
  const cv::Mat1b no_edges = cv::Mat1b::zeros(edges.size());
  const auto seam = test::componentNear(edges, {250, 250}, 300);
  EXPECT_THAT(correspondSeam({grey8, grey8, edges, no_edges}, seam, geometry).message(),
              HasSubstr("no correspondence"));
  // A horizontal drawn line on a blank image: along the scanlines everywhere.
  cv::Mat1b line_edges = cv::Mat1b::zeros(edges.size());
  cv::Mat line_grey(edges.size(), CV_8U, cv::Scalar(150));
  cv::line(line_edges, {60, 200}, {200, 200}, 255);
  cv::line(line_edges, {260, 200}, {400, 200}, 255);
  cv::line(line_grey, {60, 200}, {200, 200}, 40);
  cv::line(line_grey, {260, 200}, {400, 200}, 40);
  std::vector<cv::Point> horizontal;
  for (int x = 60; x <= 200; ++x) horizontal.emplace_back(x, 200);
  EXPECT_THAT(correspondSeam({line_grey, line_grey, line_edges, line_edges}, horizontal, geometry).message(),
              HasSubstr("along the scanlines"));
}

// With a depth range that leaves out the seam's copy, what is left to match is other
// edges: the result must be a refusal that names the range, never a path.
TEST(Correspondence, CopyOutsideTheDepthRangeIsRefused) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kWeld;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat grey8 = toGrey8(scene.complex);
  const cv::Mat1b edges = test::edgesForStyle(grey8, SeamStyle::kDarkLine);
  const PsvsMatchGeometry in_range(*scene.psvs, {300, 500});
  const PsvsMatchGeometry too_far(*scene.psvs, {800, 3000});
  for (const auto& truth : scene.ground_truth.seams) {
    const auto pixels = in_range.model().project(truth.points[truth.points.size() / 2]);
    const auto seam = test::componentNear(edges, {pixels->right.x(), pixels->right.y()});
    ASSERT_GT(seam.size(), 20u);
    const auto good = correspondSeam({grey8, grey8, edges, edges}, seam, in_range);
    ASSERT_TRUE(good) << good.message();
    EXPECT_EQ(good->out_of_range_points, 0);
    const auto refused = correspondSeam({grey8, grey8, edges, edges}, seam, too_far);
    ASSERT_FALSE(refused) << "seam " << truth.id << ": a match outside the depth range was accepted";
    EXPECT_THAT(refused.message(), HasSubstr("800..3000 mm")) << refused.message();
  }
}

// One stray pixel pair at the histogram's peak: the fit would extrapolate a path from a
// single measurement; it is refused instead.
TEST(Correspondence, TooFewDirectMatchesAreRefused) {
  cv::Mat1b reference_edges = cv::Mat1b::zeros(300, 400), other_edges = cv::Mat1b::zeros(300, 400);
  cv::Mat grey(300, 400, CV_8U, cv::Scalar(200));
  // A vertical dark line in the left view; in the right view only a 2-pixel stub of it.
  cv::line(reference_edges, {300, 50}, {300, 250}, 255);
  cv::line(grey, {300, 50}, {300, 250}, 40, 2);
  cv::line(other_edges, {250, 150}, {250, 151}, 255);
  cv::Mat other_grey(300, 400, CV_8U, cv::Scalar(200));
  cv::line(other_grey, {250, 150}, {250, 151}, 40, 2);
  std::vector<cv::Point> seam;
  for (int y = 50; y <= 250; ++y) seam.emplace_back(300, y);
  const RectifiedStereoGeometry geometry = rectifiedPair(200, 150);
  const auto result = correspondSeam({grey, other_grey, reference_edges, other_edges}, seam, geometry);
  ASSERT_FALSE(result);
  EXPECT_THAT(result.message(), HasSubstr("no reliable correspondence")) << result.message();
}

}  // namespace
}  // namespace seampilot
