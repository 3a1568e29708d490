// Dense disparity speed (issue 7 target): our Birchfield-Tomasi DP vs OpenCV StereoSGBM
// (MODE_SGBM_3WAY, block 5) on the same 640 x 480 input with 64 disparities, in the same
// run. Input: the real Middlebury Aloe pair resized to 640 x 480. Time = wall time
// (UseRealTime), CPU = the whole process's CPU time over all threads (MeasureProcessCPUTime).
//   BM_BtDp640x480/<threads>/<variant>: BtStereoParameters::threads (1 or 2); variant 0 = the
//     defaults (AVX2 where the CPU has it), 1 = the 128-bit baseline, 2 = defaults plus
//     left_right_check;
//   BM_Sgbm640x480/<threads>: 0 = OpenCV's default thread count, 1 = cv::setNumThreads(1).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "seampilot/core/disparity.h"

namespace seampilot {
namespace {

struct Pair {
  cv::Mat left, right;
};

const Pair& aloe640() {
  static const Pair pair = [] {
    const std::filesystem::path dir = std::filesystem::path(SEAMPILOT_SHARED_DATA_DIR) / "opencv-samples";
    Pair result;
    const cv::Mat left = cv::imread((dir / "aloeL.jpg").string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread((dir / "aloeR.jpg").string(), cv::IMREAD_GRAYSCALE);
    if (left.empty() || right.empty()) return result;
    cv::resize(left, result.left, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    cv::resize(right, result.right, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    return result;
  }();
  return pair;
}

void run(benchmark::State& state, const DisparityMatcher& matcher, int threads) {
  const Pair& pair = aloe640();
  if (pair.left.empty()) {
    state.SkipWithError("Aloe images missing in " SEAMPILOT_SHARED_DATA_DIR);
    return;
  }
  const int previous = cv::getNumThreads();
  if (threads > 0) cv::setNumThreads(threads);
  for (auto _ : state) {
    cv::Mat disparity = matcher.compute(pair.left, pair.right);
    benchmark::DoNotOptimize(disparity.data);
  }
  cv::setNumThreads(previous);
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}

BtStereoParameters btParameters() {
  BtStereoParameters parameters;
  parameters.max_disparity = 63;
  return parameters;
}

void BM_BtDp640x480(benchmark::State& state) {
  BtStereoParameters parameters = btParameters();
  parameters.threads = int(state.range(0));
  parameters.simd = state.range(1) == 1 ? BtSimd::kBaseline : BtSimd::kAuto;
  parameters.left_right_check = state.range(1) == 2;
  state.SetLabel(std::string(parameters.simd == BtSimd::kAuto && btAvx2Supported() ? "avx2" : "baseline") +
                 (parameters.left_right_check ? " left-right check" : ""));
  run(state, *makeBtMatcher(parameters), 0);
}
void BM_Sgbm640x480(benchmark::State& state) {
  run(state, *makeSgbmMatcher(63), int(state.range(0)));
}

// With --benchmark_enable_random_interleaving the repetitions of all variants alternate, so
// that both matchers see the same machine load.
BENCHMARK(BM_BtDp640x480)
    ->Args({2, 0})
    ->Args({1, 0})
    ->Args({2, 1})
    ->Args({1, 1})
    ->Args({2, 2})
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sgbm640x480)->Arg(0)->Arg(1)->MeasureProcessCPUTime()->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace seampilot

BENCHMARK_MAIN();
