// Property test of the safety envelope, the only maker of CheckedCorrection: over 100,000
// randomised cycles (random modes, poses, corrections from tiny to absurd, NaN, host misses
// that feed the watchdog, emergency stops, resets) every correction the envelope lets
// through, encoded to the wire and decoded as the controller reads it, moves the flange
// within the workspace box and within the per-cycle translation and rotation limits (up to
// the wire's resolution); a stopped envelope lets nothing but hold() through until reset().
// (The host-level streaming faults are covered by the ALTER client tests; this is the check
// every one of them relies on.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "seampilot/robot/alter_protocol.h"
#include "seampilot/robot/safety.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

constexpr int kCycles = 100000;

Eigen::Vector3d randomVector(double scale) {
  return {test::uniform(-scale, scale), test::uniform(-scale, scale), test::uniform(-scale, scale)};
}

Correction randomCorrection(double step_limit, double rotation_limit) {
  Correction c;
  switch (test::rng()() % 6) {
    case 0:  // small: usually allowed
      c.translation = randomVector(0.5 * step_limit / std::sqrt(3.0));
      c.rotation = randomVector(0.5 * rotation_limit / std::sqrt(3.0));
      break;
    case 1:  // near the limits
      c.translation = randomVector(1.2 * step_limit / std::sqrt(3.0));
      c.rotation = randomVector(1.2 * rotation_limit / std::sqrt(3.0));
      break;
    case 2:  // far too large
      c.translation = randomVector(100 * step_limit);
      c.rotation = randomVector(3.0);
      break;
    case 3:  // non-finite
      c.translation = {std::numeric_limits<double>::quiet_NaN(), 0, 0};
      if (test::rng()() % 2) c.translation.x() = std::numeric_limits<double>::infinity();
      break;
    case 4:  // a big jump toward the box's wall
      c.translation = {0, 0, -test::uniform(0, 2000)};
      break;
    default:
      break;  // zero
  }
  return c;
}

TEST(SafetyProperty, NoCorrectionOutsideTheEnvelopeOver100000RandomCycles) {
  SafetyLimits limits;
  limits.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-600, -600, -100), Eigen::Vector3d(900, 600, 800));
  limits.max_step = 5.0;
  limits.max_speed = 150.0;
  limits.max_rotation_step = 0.5 * M_PI / 180;
  limits.watchdog_cycles = 3;
  const Duration period = std::chrono::milliseconds(28);
  SafetyEnvelope envelope(limits, period);
  const auto codec = makeProjectAlterCodec();
  const double step_limit = envelope.translationStepLimit();
  const double translation_tolerance = 2 * codec->correctionTranslationStep() + 1e-9;
  const double rotation_tolerance = 2 * codec->correctionRotationStep() + 1e-12;

  Isometry3 start = Isometry3::Identity();
  start.translation() = Eigen::Vector3d(600, 100, 300);
  Isometry3 current = start;
  AlterMode mode;
  int accepted = 0, rejected = 0, stops = 0, emergency_stops = 0, misses_in_a_row = 0;
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    // Now and then a new session: another mode, a reset, another start pose; a stop is also
    // reset after a few cycles, as an operator would.
    if (cycle % 500 == 0 || (envelope.isStopped() && test::rng()() % 4 == 0)) {
      mode.frame = test::rng()() % 2 ? AlterFrame::kWorld : AlterFrame::kTool;
      mode.cumulative = test::rng()() % 2;
      envelope.reset();
      start = current;
      misses_in_a_row = 0;
    }
    const auto event = test::rng()() % 100;
    if (event < 3) {  // the host application supplied nothing this cycle
      envelope.missedByHost();
      ++misses_in_a_row;
      if (misses_in_a_row >= limits.watchdog_cycles) {
        EXPECT_TRUE(envelope.isStopped())
            << "cycle " << cycle << ": the watchdog did not stop after " << misses_in_a_row << " missed cycles";
      }
      continue;
    }
    if (event == 3) {
      envelope.emergencyStop("property test");
      ++emergency_stops;
      EXPECT_TRUE(envelope.isEmergencyStop());
    }
    envelope.suppliedByHost();
    misses_in_a_row = 0;
    const bool was_stopped = envelope.isStopped();
    const Correction asked = randomCorrection(step_limit, limits.max_rotation_step);
    // Non-cumulative modes carry the whole offset from the start pose: ask for "the current
    // offset plus the step" as a host would.
    Correction request = asked;
    if (!mode.cumulative) {
      const Isometry3 target = poseAfter({mode.frame, true}, asked, current, start);
      request = correctionToward(mode, target, current, start);
      if (!asked.translation.allFinite()) request.translation = asked.translation;
    }
    auto checked = envelope.check(static_cast<std::uint32_t>(cycle), request, mode, current, start);
    if (!checked) {
      ++rejected;
      if (!was_stopped) ++stops;
      EXPECT_TRUE(envelope.isStopped()) << "a refused correction must latch the stop";
      // What the session sends instead: hold(), always allowed, keeps the robot where it is.
      const CheckedCorrection held = envelope.hold(static_cast<std::uint32_t>(cycle), mode, current, start);
      const Isometry3 after = poseAfter(mode, held.correction(), current, start);
      EXPECT_LE((after.translation() - current.translation()).norm(), translation_tolerance);
      continue;
    }
    EXPECT_FALSE(was_stopped) << "cycle " << cycle << ": a stopped envelope let a correction through";
    ++accepted;
    // What the controller reads off the wire.
    const Bytes bytes = codec->encode(HostMessage{*checked});
    auto decoded = codec->decodeHost(bytes);
    ASSERT_TRUE(decoded) << decoded.message();
    const auto* received = std::get_if<ReceivedCorrection>(&*decoded);
    ASSERT_NE(received, nullptr);
    const Isometry3 after = poseAfter(mode, received->correction, current, start);
    const double step = (after.translation() - current.translation()).norm();
    const double rotation = Eigen::AngleAxisd(current.linear().transpose() * after.linear()).angle();
    ASSERT_LE(step, step_limit + translation_tolerance) << "cycle " << cycle << " (" << toString(mode) << ")";
    ASSERT_LE(rotation, limits.max_rotation_step + rotation_tolerance) << "cycle " << cycle;
    ASSERT_TRUE(limits.workspace.exteriorDistance(after.translation()) <= translation_tolerance)
        << "cycle " << cycle << ": flange at " << after.translation().transpose() << " leaves the box";
    current = after;
  }
  std::printf("%d cycles: %d accepted, %d refused, %d stops (%d emergency)\n", kCycles, accepted, rejected, stops,
              emergency_stops);
  // The run must exercise both sides of the envelope, else it proves nothing.
  EXPECT_GT(accepted, kCycles / 10);
  EXPECT_GT(stops, 100);
  EXPECT_GT(emergency_stops, 100);
}

}  // namespace
}  // namespace seampilot::robot
