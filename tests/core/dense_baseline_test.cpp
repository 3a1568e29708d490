// Issue 3's accuracy comparison with the dense alternative: on the benchmark's weld scene
// (PSVS, a_u = 1000 px, b = 80 mm, textured tilted plate at 350-450 mm, the benchmark's
// pipeline gaussian 3 + otsu + thin), the seed-based correspondence against OpenCV's
// StereoSGBM over the complex image with its disparities sampled along the same seam pixels
// (tests/dense_baseline.h, the configuration BM_DenseSgbmBaseline512 times). Both against the
// synthesized seams' centrelines, with the same depth range. The same comparison on the
// two-camera rig (f = 1000 px, b = 80 mm, distortion and toe-in), SGBM on the rectified pair.
#include "dense_baseline.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "scene_fixtures.h"
#include "seampilot/core/correspondence.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/rectification.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/core/seams.h"

namespace seampilot {
namespace {

struct MethodErrors {
  test::ErrorStats error;
  double coverage = 0;  // of the true seam (samples with a point within 1 mm)
  double valid = 0;     // share of the seam's pixels that gave a point
};

TEST(DenseBaseline, SeedCorrespondenceBeatsSgbmSampledAlongTheSeamOnTheWeldScene) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kWeld;
  const SynthesizedScene scene = synthesize(options);
  const cv::Mat complex = toGrey8(scene.complex);
  const Pipeline pipeline = test::benchmarkPipeline();
  const auto outputs = pipeline.run(complex);
  ASSERT_TRUE(outputs) << outputs.message();
  const cv::Mat1b edges = outputs->back();
  const PsvsMatchGeometry geometry(*scene.psvs, {300, 500});

  // Each seam picked on its left-view copy (SGBM's reference: its partner lies at smaller u).
  SeamSet seams(edges.size());
  for (const auto& truth : scene.ground_truth.seams) {
    const auto pixels = geometry.model().project(truth.points[truth.points.size() / 2]);
    ASSERT_TRUE(pixels);
    ASSERT_LT(pixels->right.x(), pixels->left.x());
    ASSERT_TRUE(seams.addBySeed(edges, cv::Point(cvRound(pixels->left.x()), cvRound(pixels->left.y())), 8))
        << "seam " << truth.id;
  }
  std::vector<std::vector<cv::Point>> seam_pixels;
  for (const auto& seam : seams.seams()) seam_pixels.push_back(seam.pixels);
  const test::SgbmDisparityRange range = test::sgbmRangeFor(geometry, ViewRole::kLeft, seam_pixels);
  cv::Mat disparity;
  test::makeSeamBaselineSgbm(range)->compute(complex, complex, disparity);

  std::printf("weld scene, depth range 300..500 mm, SGBM disparities %d..%d:\n", range.min_disparity,
              range.min_disparity + range.num_disparities - 1);
  std::vector<MethodErrors> ours, dense;
  for (size_t s = 0; s < scene.ground_truth.seams.size(); ++s) {
    const SeamGroundTruth& truth = scene.ground_truth.seams[s];
    const auto correspondence = correspondSeam({complex, complex, edges, edges}, seam_pixels[s], geometry);
    ASSERT_TRUE(correspondence) << "seam " << truth.id << ": " << correspondence.message();
    std::vector<Eigen::Vector3d> points;
    for (const auto& polyline : correspondence->polylines) {
      for (const auto& point : polyline) {
        if (auto triangulated = geometry.triangulate(correspondence->reference_role, point.reference, point.other)) {
          points.push_back(triangulated->camera_point);
        }
      }
    }
    ours.push_back({test::errorAgainst(points, truth), test::coverageOf(truth, points),
                    static_cast<double>(points.size()) / static_cast<double>(seam_pixels[s].size())});
    const test::DenseSeamSamples samples =
        test::sampleDisparityAlongSeam(disparity, geometry, ViewRole::kLeft, seam_pixels[s], range);
    dense.push_back({test::errorAgainst(samples.points, truth), test::coverageOf(truth, samples.points),
                     static_cast<double>(samples.points.size()) / static_cast<double>(samples.seam_pixels)});
    std::printf(
        "  seam %d (%zu px): seed-based RMS %.3f max %.3f mm, %.0f %% of the pixels, covers %.0f %%;"
        " SGBM RMS %.3f max %.3f mm, %.0f %% of the pixels, covers %.0f %%\n",
        truth.id, seam_pixels[s].size(), ours.back().error.rms, ours.back().error.max, 100 * ours.back().valid,
        100 * ours.back().coverage, dense.back().error.rms, dense.back().error.max, 100 * dense.back().valid,
        100 * dense.back().coverage);
  }
  for (size_t s = 0; s < ours.size(); ++s) {
    // The harness itself: SGBM estimates most of each seam (else the comparison is void).
    EXPECT_GT(dense[s].valid, 0.5) << "seam " << s;
    // Issue 3: ours at no worse accuracy than the dense baseline, on every seam, as RMS, as
    // max and as coverage of the true seam.
    EXPECT_LT(ours[s].error.rms, dense[s].error.rms) << "seam " << s;
    EXPECT_LT(ours[s].error.max, dense[s].error.max) << "seam " << s;
    EXPECT_GE(ours[s].coverage, dense[s].coverage) << "seam " << s;
  }
}

TEST(DenseBaseline, SeedCorrespondenceBeatsSgbmSampledAlongTheSeamWithTwoCameras) {
  for (const SeamShape shape : {SeamShape::kStraight, SeamShape::kArc, SeamShape::kPolyline, SeamShape::kSquare}) {
    SynthesisOptions options;
    options.rig = SynthRig::kStereo;
    options.scene.shape = shape;
    const SynthesizedScene scene = synthesize(options);
    const StereoRectifier rectifier(*scene.stereo);
    const auto pair = rectifier.rectify(toGrey8(scene.left), toGrey8(scene.right));
    ASSERT_TRUE(pair) << pair.message();
    const cv::Mat1b left_edges = test::edgesForStyle(pair->left, SeamStyle::kDarkLine);
    const cv::Mat1b right_edges = test::edgesForStyle(pair->right, SeamStyle::kDarkLine);
    const RectifiedStereoGeometry geometry(rectifier.rectification(), {300, 500});
    std::vector<std::vector<cv::Point>> seam_pixels;
    for (const auto& truth : scene.ground_truth.seams) {
      const Eigen::Vector2d click = scene.stereo->left.project(truth.points[truth.points.size() / 2]);
      seam_pixels.push_back(test::componentNear(left_edges, rectifier.rectifiedFromLeft({click.x(), click.y()})));
      ASSERT_GT(seam_pixels.back().size(), 20u) << toString(shape);
    }
    const test::SgbmDisparityRange range = test::sgbmRangeFor(geometry, ViewRole::kLeft, seam_pixels);
    cv::Mat disparity;
    test::makeSeamBaselineSgbm(range)->compute(pair->left, pair->right, disparity);
    for (size_t s = 0; s < seam_pixels.size(); ++s) {
      const SeamGroundTruth& truth = scene.ground_truth.seams[s];
      const auto correspondence =
          correspondSeam({pair->left, pair->right, left_edges, right_edges}, seam_pixels[s], geometry);
      ASSERT_TRUE(correspondence) << toString(shape) << ": " << correspondence.message();
      std::vector<Eigen::Vector3d> points;
      for (const auto& polyline : correspondence->polylines) {
        for (const auto& point : polyline) {
          if (auto triangulated = geometry.triangulate(ViewRole::kLeft, point.reference, point.other)) {
            points.push_back(triangulated->camera_point);
          }
        }
      }
      const test::ErrorStats ours = test::errorAgainst(points, truth);
      const double ours_coverage = test::coverageOf(truth, points);
      const test::DenseSeamSamples samples =
          test::sampleDisparityAlongSeam(disparity, geometry, ViewRole::kLeft, seam_pixels[s], range);
      const test::ErrorStats dense = test::errorAgainst(samples.points, truth);
      const double dense_coverage = test::coverageOf(truth, samples.points);
      std::printf(
          "two cameras, %s dark line (%zu px), SGBM disparities %d..%d: seed-based RMS %.3f max %.3f mm,"
          " covers %.0f %%; SGBM RMS %.3f max %.3f mm, %.0f %% of the pixels, covers %.0f %%\n",
          toString(shape).c_str(), seam_pixels[s].size(), range.min_disparity,
          range.min_disparity + range.num_disparities - 1, ours.rms, ours.max, 100 * ours_coverage, dense.rms,
          dense.max, 100.0 * static_cast<double>(samples.points.size()) / static_cast<double>(samples.seam_pixels),
          100 * dense_coverage);
      EXPECT_GT(samples.points.size(), samples.seam_pixels / 2) << toString(shape);
      EXPECT_LT(ours.rms, dense.rms) << toString(shape);
      EXPECT_LT(ours.max, dense.max) << toString(shape);
      EXPECT_GE(ours_coverage, dense_coverage) << toString(shape);
    }
  }
}

}  // namespace
}  // namespace seampilot
