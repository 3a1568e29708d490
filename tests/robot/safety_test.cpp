#include "seampilot/robot/safety.h"

#include <gtest/gtest.h>

#include <thread>

#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Isometry3 somePose() {
  return makeIsometry(Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix(),
                      Eigen::Vector3d(700, 150, 200));
}

Correction translation(double x, double y, double z) {
  Correction c;
  c.translation = {x, y, z};
  return c;
}

const AlterMode kWorld{AlterFrame::kWorld, true};

TEST(Safety, AcceptsWithinLimitsAndLatchesOnAStepViolation) {
  SafetyEnvelope envelope(SafetyLimits{}, 28ms);
  // 250 mm/s * 28 ms = 7 mm per cycle, below the 8 mm step limit.
  EXPECT_NEAR(envelope.translationStepLimit(), 7.0, 1e-12);
  const Isometry3 pose = somePose();
  auto ok = envelope.check(1, translation(4, 4, 3), kWorld, pose, pose);
  ASSERT_TRUE(ok) << ok.message();
  EXPECT_EQ(ok->cycle(), 1u);
  auto too_far = envelope.check(2, translation(5, 5, 0), kWorld, pose, pose);
  ASSERT_FALSE(too_far);
  EXPECT_NE(too_far.message().find("cycle 2: step of 7.07"), std::string::npos) << too_far.message();
  EXPECT_TRUE(envelope.isStopped());
  // Latched: even a small correction is refused until reset.
  auto after = envelope.check(3, translation(0.1, 0, 0), kWorld, pose, pose);
  ASSERT_FALSE(after);
  EXPECT_NE(after.message().find("safety envelope stopped"), std::string::npos);
  envelope.reset();
  EXPECT_TRUE(envelope.check(4, translation(0.1, 0, 0), kWorld, pose, pose));
}

TEST(Safety, RotationStepAndWorkspace) {
  SafetyEnvelope envelope(SafetyLimits{}, 28ms);
  const Isometry3 pose = somePose();
  Correction turn;
  turn.rotation = {0, 0.9 * kDeg, 0};
  EXPECT_TRUE(envelope.check(1, turn, {AlterFrame::kTool, true}, pose, pose));
  turn.rotation = {0, 1.1 * kDeg, 0};
  auto bad = envelope.check(2, turn, {AlterFrame::kTool, true}, pose, pose);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("rotation step of 1.1"), std::string::npos) << bad.message();
  envelope.reset();
  Isometry3 edge = pose;
  edge.translation() = Eigen::Vector3d(1398, 0, 0);
  auto out = envelope.check(3, translation(3, 0, 0), kWorld, edge, edge);
  ASSERT_FALSE(out);
  EXPECT_NE(out.message().find("leave the workspace box at (1401"), std::string::npos) << out.message();
  envelope.reset();
  Correction nan;
  nan.translation.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(envelope.check(4, nan, kWorld, pose, pose));
}

TEST(Safety, NonCumulativeStepIsMeasuredFromTheReportedPose) {
  SafetyEnvelope envelope(SafetyLimits{}, 28ms);
  const Isometry3 start = somePose();
  const AlterMode offset_mode{AlterFrame::kWorld, false};
  Isometry3 current = start;
  current.translation() += Eigen::Vector3d(50, 0, 0);  // 50 mm of accumulated offset
  // An offset of 54 mm from the start is a 4 mm step from where the robot is.
  EXPECT_TRUE(envelope.check(1, translation(54, 0, 0), offset_mode, current, start));
  // An offset of 10 mm would jump back by 40 mm.
  EXPECT_FALSE(envelope.check(2, translation(10, 0, 0), offset_mode, current, start));
  // hold() keeps the robot where it is in either mode.
  const CheckedCorrection hold = envelope.hold(3, offset_mode, current, start);
  EXPECT_MATRIX_NEAR(poseAfter(offset_mode, hold.correction(), current, start).matrix(), current.matrix(), 1e-9);
  EXPECT_TRUE(envelope.hold(4, kWorld, current, start).correction().isZero());
}

TEST(Safety, WatchdogStopsAfterKMissedHostCycles) {
  SafetyLimits limits;
  limits.watchdog_cycles = 3;
  SafetyEnvelope envelope(limits, 28ms);
  envelope.missedByHost();
  envelope.missedByHost();
  envelope.suppliedByHost();
  envelope.missedByHost();
  envelope.missedByHost();
  EXPECT_FALSE(envelope.isStopped());
  envelope.missedByHost();
  EXPECT_TRUE(envelope.isStopped());
  EXPECT_NE(envelope.stopReason().find("watchdog: the host supplied no correction for 3"), std::string::npos);
}

TEST(Safety, EmergencyStopFromAnotherThread) {
  SafetyEnvelope envelope(SafetyLimits{}, 28ms);
  const Isometry3 pose = somePose();
  std::thread operator_thread([&] { envelope.emergencyStop("operator pressed e-stop"); });
  operator_thread.join();
  EXPECT_TRUE(envelope.isEmergencyStop());
  auto refused = envelope.check(1, Correction{}, kWorld, pose, pose);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("emergency stop: operator pressed e-stop"), std::string::npos);
}

// Thousands of random corrections: everything accepted is within the limits, everything
// beyond them is refused.
TEST(Safety, NoAcceptedCorrectionExceedsTheLimits) {
  SafetyLimits limits;
  SafetyEnvelope envelope(limits, 28ms);
  const double step_limit = envelope.translationStepLimit();
  int accepted = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    envelope.reset();
    const AlterMode mode{trial % 2 ? AlterFrame::kTool : AlterFrame::kWorld, (trial / 2) % 2 == 0};
    const Isometry3 start = somePose();
    Isometry3 current = start;
    current.translation() += Eigen::Vector3d(test::uniform(-20, 20), test::uniform(-20, 20), test::uniform(-20, 20));
    Correction c;
    c.translation = Eigen::Vector3d(test::uniform(-6, 6), test::uniform(-6, 6), test::uniform(-6, 6));
    c.rotation = Eigen::Vector3d(test::uniform(-1, 1), test::uniform(-1, 1), test::uniform(-1, 1)) * kDeg;
    if (!mode.cumulative) {
      // A small change of the offset that holds the robot where it is.
      const Correction hold = correctionToward(mode, current, current, start);
      c = correctionFromTransform(correctionTransform(hold) * correctionTransform(c));
    }
    auto result = envelope.check(static_cast<std::uint32_t>(trial), c, mode, current, start);
    const Isometry3 predicted = poseAfter(mode, c, current, start);
    const double step = (predicted.translation() - current.translation()).norm();
    const double rotation = rotationDistance(predicted.linear(), current.linear());
    const bool within = step <= step_limit && rotation <= limits.max_rotation_step;
    EXPECT_EQ(result.isOk(), within) << "step " << step << " rotation " << rotation;
    accepted += result.isOk();
  }
  EXPECT_GT(accepted, 2000);
  EXPECT_LE(envelope.counters().largest_step, step_limit);
}

TEST(Safety, BadLimitsAreRejected) {
  SafetyLimits limits;
  limits.max_speed = 0;
  EXPECT_NE(limits.check().message().find("max speed"), std::string::npos);
  EXPECT_THROW(SafetyEnvelope(limits, 28ms), ContractError);
  SafetyLimits empty;
  empty.workspace = Eigen::AlignedBox3d();
  EXPECT_FALSE(empty.check());
  SafetyLimits watchdog;
  watchdog.watchdog_cycles = 0;
  EXPECT_FALSE(watchdog.check());
  EXPECT_THROW(SafetyEnvelope(SafetyLimits{}, 0ms), ContractError);
}

// The codec encodes only what the envelope made.
TEST(Safety, CheckedCorrectionsRoundTripThroughTheCodec) {
  SafetyEnvelope envelope(SafetyLimits{}, 28ms);
  const auto codec = makeProjectAlterCodec();
  const Isometry3 pose = somePose();
  for (int trial = 0; trial < 500; ++trial) {
    Correction c;
    c.translation = Eigen::Vector3d(test::uniform(-4, 4), test::uniform(-4, 4), test::uniform(-4, 4));
    c.rotation = Eigen::Vector3d(test::uniform(-0.5, 0.5), test::uniform(-0.5, 0.5), test::uniform(-0.5, 0.5)) * kDeg;
    auto checked = envelope.check(static_cast<std::uint32_t>(trial * 977), c, kWorld, pose, pose);
    ASSERT_TRUE(checked) << checked.message();
    const Bytes bytes = codec->encode(HostMessage(*checked));
    ASSERT_EQ(bytes.size(), 31u);
    auto decoded = codec->decodeHost(bytes);
    ASSERT_TRUE(decoded) << decoded.message();
    const auto& received = std::get<ReceivedCorrection>(*decoded);
    EXPECT_EQ(received.cycle, checked->cycle());
    EXPECT_MATRIX_NEAR(received.correction.translation, c.translation, codec->correctionTranslationStep() / 2 + 1e-12);
    EXPECT_MATRIX_NEAR(received.correction.rotation, c.rotation, codec->correctionRotationStep() / 2 + 1e-15);
  }
}

}  // namespace
}  // namespace seampilot::robot
