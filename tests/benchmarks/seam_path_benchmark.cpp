// Seam to path speed (issue 3 targets), single thread:
//  - correspondence + ordering + triangulation of a ~1,000-pixel seam (target <= 0.2 ms);
//  - the whole job from a loaded 512x512 complex image to a written path: 3-step pipeline,
//    3 seams, 100 points each (target <= 5 ms);
//  - the dense baseline: OpenCV StereoSGBM over the image, disparities sampled along the
//    seams and triangulated, in the same run (ours should be >= 20x faster at no worse
//    accuracy; tests/core/dense_baseline_test.cpp measures both accuracies with the same
//    SGBM configuration, tests/dense_baseline.h).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "../dense_baseline.h"
#include "seampilot/core/correspondence.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/core/seams.h"
#include "seampilot/core/weld_path.h"

namespace seampilot {
namespace {

using SceneSeamType = SceneSeam;

// A tall PSVS view of a zig-zag seam about 1,000 px long, steep everywhere.
struct LongSeamScene {
  PsvsParameters rig;
  cv::Mat grey, edges;
  std::vector<cv::Point> seam;
};

const LongSeamScene& longSeamScene() {
  static const LongSeamScene scene = [] {
    LongSeamScene result;
    result.rig = makeSyntheticPsvs();
    result.rig.image_height = 1100;
    result.rig.v_0 = 550;
    Scene model;
    model.camera_from_plate = Isometry3::Identity();
    model.camera_from_plate.translation() = Eigen::Vector3d(0, 0, 400);
    model.plate_min = {-150, -260};
    model.plate_max = {150, 260};
    SceneSeamType seam;
    seam.id = 1;
    for (int k = 0; k <= 15; ++k) seam.points.emplace_back(k % 2 ? 8.0 : -8.0, -190.0 + 25.0 * k);
    model.seams.push_back(seam);
    RenderOptions render;
    render.supersample = 3;
    result.grey = toGrey8(renderPsvsComplex(model, result.rig, render));
    const Pipeline pipeline = test::benchmarkPipeline();
    result.edges = pipeline.run(result.grey)->back();
    // The right view's copy: the left part of the image.
    const PsvsModel psvs(result.rig);
    const auto click = psvs.project(model.cameraPoint({0, 0}))->right;
    SeamSet seams(result.grey.size());
    if (!seams.addBySeed(result.edges, cv::Point(cvRound(click.x()), cvRound(click.y())), 10)) std::abort();
    result.seam = seams.seams().front().pixels;
    return result;
  }();
  return scene;
}

void BM_CorrespondenceOrderingTriangulation(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto& scene = longSeamScene();
  const PsvsMatchGeometry geometry(scene.rig);
  const ViewImages images{scene.grey, scene.grey, scene.edges, scene.edges};
  PathOptions path_options;
  path_options.points = 100;
  for (auto _ : state) {
    auto correspondence = correspondSeam(images, scene.seam, geometry);
    auto path = computeSeamPath(*correspondence, geometry, path_options);
    benchmark::DoNotOptimize(path);
  }
  state.counters["seam_px"] = static_cast<double>(scene.seam.size());
}
BENCHMARK(BM_CorrespondenceOrderingTriangulation)->Unit(benchmark::kMillisecond);

struct WeldSample {
  SynthesizedScene scene;
  cv::Mat complex;
  std::vector<cv::Point> clicks;
};

const WeldSample& weldSample() {
  static const WeldSample sample = [] {
    WeldSample result;
    SynthesisOptions options;
    options.scene.shape = SeamShape::kWeld;
    result.scene = synthesize(options);
    result.complex = toGrey8(result.scene.complex);
    const PsvsModel psvs(*result.scene.psvs);
    for (const auto& truth : result.scene.ground_truth.seams) {
      const auto pixel = psvs.project(truth.points[truth.points.size() / 2])->right;
      result.clicks.emplace_back(cvRound(pixel.x()), cvRound(pixel.y()));
    }
    return result;
  }();
  return sample;
}

void runWholeJob512(benchmark::State& state, DepthRange depth_range) {
  cv::setNumThreads(1);
  const auto& sample = weldSample();
  const Pipeline pipeline = test::benchmarkPipeline();
  const PsvsMatchGeometry geometry(*sample.scene.psvs, depth_range);
  PathOptions path_options;
  path_options.points = 100;
  path_options.flange_from_camera = sample.scene.flange_from_camera;
  path_options.world_from_flange = sample.scene.world_from_flange;
  const auto out = std::filesystem::temp_directory_path() / "seampilot_bench_path.txt";
  for (auto _ : state) {
    auto outputs = pipeline.run(sample.complex);
    const cv::Mat& edges = outputs->back();
    SeamSet seams(edges.size());
    for (const auto& click : sample.clicks) {
      if (!seams.addBySeed(edges, click, 8)) std::abort();
    }
    std::vector<SeamPath> paths;
    for (const auto& seam : seams.seams()) {
      auto correspondence = correspondSeam({sample.complex, sample.complex, edges, edges}, seam.pixels, geometry);
      if (!correspondence) std::abort();
      auto path = computeSeamPath(*correspondence, geometry, path_options);
      paths.push_back(std::move(*path));
    }
    if (!writePathFile(out, paths, PathFormat::kText)) std::abort();
  }
  std::filesystem::remove(out);
}
void BM_WholeJob512(benchmark::State& state) {
  runWholeJob512(state, DepthRange{});
}
BENCHMARK(BM_WholeJob512)->Unit(benchmark::kMillisecond);

// With the depth range the dense baseline is given (300..500 mm): the edge window and the
// histogram shrink with it.
void BM_WholeJob512DepthRange300To500(benchmark::State& state) {
  runWholeJob512(state, DepthRange{300, 500});
}
BENCHMARK(BM_WholeJob512DepthRange300To500)->Unit(benchmark::kMillisecond);

// Baseline: dense StereoSGBM over the PSVS complex image matched against itself (disparities
// of the left view's copies, the range the depth range 300..500 mm allows), then sampled
// along the three seams (picked on their left-view copies beforehand, not timed) and
// triangulated. The pipeline is not timed here: the baseline gets the seams for free.
void BM_DenseSgbmBaseline512(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto& sample = weldSample();
  const PsvsMatchGeometry geometry(*sample.scene.psvs, {300, 500});
  const Pipeline pipeline = test::benchmarkPipeline();
  const cv::Mat edges = pipeline.run(sample.complex)->back();
  SeamSet seams(edges.size());
  const PsvsModel psvs(*sample.scene.psvs);
  for (const auto& truth : sample.scene.ground_truth.seams) {
    const auto pixel = psvs.project(truth.points[truth.points.size() / 2])->left;
    if (!seams.addBySeed(edges, cv::Point(cvRound(pixel.x()), cvRound(pixel.y())), 8)) std::abort();
  }
  std::vector<std::vector<cv::Point>> seam_pixels;
  for (const auto& seam : seams.seams()) seam_pixels.push_back(seam.pixels);
  const test::SgbmDisparityRange range = test::sgbmRangeFor(geometry, ViewRole::kLeft, seam_pixels);
  auto sgbm = test::makeSeamBaselineSgbm(range);
  cv::Mat disparity;
  for (auto _ : state) {
    sgbm->compute(sample.complex, sample.complex, disparity);
    for (const auto& pixels : seam_pixels) {
      auto points = test::sampleDisparityAlongSeam(disparity, geometry, ViewRole::kLeft, pixels, range);
      benchmark::DoNotOptimize(points);
    }
  }
  state.counters["disparities"] = range.num_disparities;
}
BENCHMARK(BM_DenseSgbmBaseline512)->Unit(benchmark::kMillisecond);

// The synthesizer's weld scene as a 512x512 PSVS complex image at its default quality (S = 5,
// edge refinement k = 4): what every synthesized accuracy test pays per scene.
void BM_RenderPsvsComplexWeld512(benchmark::State& state) {
  const Scene scene = makePresetScene(SceneParameters{});
  const PsvsParameters psvs = makeSyntheticPsvs();
  for (auto _ : state) benchmark::DoNotOptimize(renderPsvsComplex(scene, psvs, RenderOptions{}));
}
BENCHMARK(BM_RenderPsvsComplexWeld512)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace seampilot

BENCHMARK_MAIN();
