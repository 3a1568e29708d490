// Stereo tracker speed (issue 7 target: <= 2 ms per stereo pair, 640 x 480, 10 targets, one
// thread): StereoTracker::processFrame (both LK pyramids, step 7 for all targets, steps 2-6
// per target) on a synthesized shaking approach (tests/core/planar_stereo_sequence.h),
// replayed forwards and backwards so that the motion stays a shake.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "../core/planar_stereo_sequence.h"
#include "seampilot/core/stereo_tracker.h"

namespace seampilot {
namespace {

void BM_TrackerStereoPair640x480(benchmark::State& state) {
  const int wanted_targets = int(state.range(0));
  const StereoRig rig = test::idealVergedRig();
  const test::PlateScene scene = test::makePlateScene();
  const std::vector<Isometry3> poses = test::shakingApproach(20, 90.0, 0.8, 4.0);
  std::vector<std::pair<cv::Mat, cv::Mat>> frames;
  for (const Isometry3& pose : poses) {
    frames.emplace_back(scene.render(rig.left, pose), scene.render(rig.right, pose * rig.right_from_left.inverse()));
  }
  const int previous_threads = cv::getNumThreads();
  cv::setNumThreads(1);
  TrackerOptions options;
  options.nominal_distance_mm = 1200;
  StereoTracker tracker = StereoTracker::create(rig, options).value();
  (void)tracker.processFrame(frames[0].first, frames[0].second);
  // Ten targets on a grid over the plate, each where a click is accepted.
  for (int k = 0; k < 40 && int(tracker.targets().size()) < wanted_targets; ++k) {
    const cv::Point2d wanted(170 + 70 * (k % 5), 120 + 60 * (k / 5));
    for (int d = 0; d < 8; ++d) {
      if (tracker.click(wanted + cv::Point2d(d, d)).kind == StereoTracker::ClickResult::Kind::kAdded) break;
    }
  }
  if (int(tracker.targets().size()) < wanted_targets) {
    state.SkipWithError("could not place the targets");
    cv::setNumThreads(previous_threads);
    return;
  }
  std::size_t step = 1;
  int direction = 1;
  for (auto _ : state) {
    const Status status = tracker.processFrame(frames[step].first, frames[step].second);
    benchmark::DoNotOptimize(status);
    if (step + direction >= frames.size() || (direction < 0 && step == 0)) direction = -direction;
    step += direction;
  }
  int live = 0;
  for (const Target& target : tracker.targets()) live += target.state != TargetState::kLost;
  state.counters["targets_live"] = live;
  cv::setNumThreads(previous_threads);
}

BENCHMARK(BM_TrackerStereoPair640x480)->Arg(10)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace seampilot

BENCHMARK_MAIN();
