// The path file reader of `seampilot-cli send` (robot::readPathFile) and what send does with
// the points before anything moves: checkPath on the PUMA 761 from the zero joints and the
// trajectory from there. Invariants: poses are rigid and finite, one line number a pose.
#include "fuzz_support.h"
#include "seampilot/robot/motion.h"
#include "seampilot/robot/puma_kinematics.h"

using namespace seampilot;
using namespace seampilot::robot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::writeInput("path.txt", fuzz::asText(data, size));
  std::vector<int> lines;
  auto points = readPathFile(file, &lines);
  if (!points) return 0;
  if (lines.size() != points->size()) fuzz::fail("line numbers do not match the points");
  for (const Isometry3& pose : *points) {
    if (!pose.matrix().allFinite() || !isRotation(pose.linear(), 1e-9)) fuzz::fail("pose not rigid and finite");
  }
  if (points->size() > 64) return 0;  // checkPath is per point; the reader was the target
  static const PumaKinematics kinematics;
  const Joints start = Joints::Zero();
  (void)checkPath(kinematics, *points, kinematics.configurationOf(start), start);
  // The trajectory only for points within reach, as send does after checkPath passes.
  for (const Isometry3& pose : *points) {
    if (pose.translation().cwiseAbs().maxCoeff() > 5000.0) return 0;
  }
  std::vector<Isometry3> waypoints = {kinematics.forward(start)};
  waypoints.insert(waypoints.end(), points->begin(), points->end());
  if (auto trajectory = PoseTrajectory::create(waypoints, MotionLimits{})) {
    if (!std::isfinite(trajectory->duration())) fuzz::fail("trajectory duration not finite");
    (void)trajectory->at(trajectory->duration() * 0.5);
  }
  return 0;
}
