#include "seampilot/robot/alter.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "seampilot/core/euler.h"
#include "seampilot/robot/alter_protocol.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

Isometry3 randomPose() {
  const Eigen::Quaterniond q(test::gaussian(1), test::gaussian(1), test::gaussian(1), test::gaussian(1));
  return makeIsometry(q.normalized().toRotationMatrix(),
                      Eigen::Vector3d(test::uniform(-800, 800), test::uniform(-800, 800), test::uniform(-300, 900)));
}

Correction randomCorrection(double mm, double rad) {
  Correction c;
  c.translation = Eigen::Vector3d(test::uniform(-mm, mm), test::uniform(-mm, mm), test::uniform(-mm, mm));
  c.rotation = Eigen::Vector3d(test::uniform(-rad, rad), test::uniform(-rad, rad), test::uniform(-rad, rad));
  return c;
}

TEST(Alter, WorldCumulativeAddsTranslationAndPremultipliesRotation) {
  const Isometry3 start = randomPose();
  AlterIntegrator alter({AlterFrame::kWorld, true}, {}, start);
  Correction step;
  step.translation = {1.0, -0.5, 0.25};
  for (int i = 0; i < 10; ++i) alter.apply(step);
  EXPECT_MATRIX_NEAR(alter.commanded().translation(), start.translation() + Eigen::Vector3d(10, -5, 2.5), 1e-9);
  EXPECT_MATRIX_NEAR(alter.commanded().linear(), start.linear(), 1e-12);
  Correction turn;
  turn.rotation = {0, 0, 0.1};
  alter.apply(turn);
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix() * start.linear();
  EXPECT_MATRIX_NEAR(alter.commanded().linear(), expected, 1e-12);
  // Rotation about the flange origin: the position does not move.
  EXPECT_MATRIX_NEAR(alter.commanded().translation(), start.translation() + Eigen::Vector3d(10, -5, 2.5), 1e-9);
}

TEST(Alter, ToolCumulativePostMultiplies) {
  const Isometry3 start = randomPose();
  AlterIntegrator alter({AlterFrame::kTool, true}, {}, start);
  Correction forward;
  forward.translation = {0, 0, 2.0};  // along the flange z axis
  for (int i = 0; i < 5; ++i) alter.apply(forward);
  EXPECT_MATRIX_NEAR(alter.commanded().translation(), start.translation() + 10.0 * start.linear().col(2), 1e-9);
  Correction twist;
  twist.rotation = {0.2, 0, 0};
  alter.apply(twist);
  const Eigen::Matrix3d expected = start.linear() * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_MATRIX_NEAR(alter.commanded().linear(), expected, 1e-12);
}

TEST(Alter, NonCumulativeReplacesTheOffset) {
  for (AlterFrame frame : {AlterFrame::kWorld, AlterFrame::kTool}) {
    const Isometry3 start = randomPose();
    AlterIntegrator alter({frame, false}, {}, start);
    const Correction first = randomCorrection(5, 0.05);
    const Correction second = randomCorrection(5, 0.05);
    alter.apply(first);
    alter.apply(second);
    EXPECT_MATRIX_NEAR(alter.commanded().matrix(), applyOffset(frame, start, second).matrix(), 1e-12);
    // What moved in the last cycle, as a cumulative increment in the same frame.
    const Isometry3 moved = applyIncrement(frame, applyOffset(frame, start, first), alter.lastApplied());
    EXPECT_MATRIX_NEAR(moved.matrix(), alter.commanded().matrix(), 1e-9);
  }
}

TEST(Alter, CorrectionTowardInvertsPoseAfterInEveryMode) {
  for (int trial = 0; trial < 500; ++trial) {
    const AlterMode mode{trial % 2 ? AlterFrame::kTool : AlterFrame::kWorld, (trial / 2) % 2 == 0};
    const Isometry3 start = randomPose();
    const Isometry3 current = start * correctionTransform(randomCorrection(50, 0.3));
    const Isometry3 target = current * correctionTransform(randomCorrection(10, 0.1));
    const Correction c = correctionToward(mode, target, current, start);
    EXPECT_MATRIX_NEAR(poseAfter(mode, c, current, start).matrix(), target.matrix(), 1e-9) << toString(mode);
  }
}

TEST(Alter, CorrectionTransformRoundTrip) {
  for (int trial = 0; trial < 200; ++trial) {
    const Correction c = randomCorrection(100, 1.5);
    const Correction back = correctionFromTransform(correctionTransform(c));
    EXPECT_MATRIX_NEAR(back.translation, c.translation, 1e-12);
    EXPECT_MATRIX_NEAR(back.rotation, c.rotation, 1e-9);
  }
  EXPECT_TRUE(correctionFromTransform(Isometry3::Identity()).isZero());
}

TEST(Alter, MissedCycleZeroIncrementDoesNotMove) {
  const Isometry3 start = randomPose();
  AlterIntegrator alter({AlterFrame::kWorld, true}, {MissedCycleKind::kZeroIncrement, 3}, start);
  Correction step;
  step.translation = {1, 0, 0};
  alter.apply(step);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(alter.miss());  // never faults by itself
  EXPECT_MATRIX_NEAR(alter.commanded().translation(), start.translation() + Eigen::Vector3d(1, 0, 0), 1e-12);
  EXPECT_EQ(alter.consecutiveMisses(), 10);
  EXPECT_TRUE(alter.lastApplied().isZero());
  alter.apply(step);
  EXPECT_EQ(alter.consecutiveMisses(), 0);
  EXPECT_EQ(alter.totalMisses(), 10u);
}

TEST(Alter, MissedCycleHoldLastRepeatsTheIncrement) {
  const Isometry3 start = randomPose();
  AlterIntegrator alter({AlterFrame::kWorld, true}, {MissedCycleKind::kHoldLast, 3}, start);
  Correction step;
  step.translation = {0, 2, 0};
  alter.apply(step);
  EXPECT_TRUE(alter.miss());
  EXPECT_TRUE(alter.miss());
  EXPECT_MATRIX_NEAR(alter.commanded().translation(), start.translation() + Eigen::Vector3d(0, 6, 0), 1e-12);
  EXPECT_MATRIX_NEAR(alter.lastApplied().translation, step.translation, 0.0);

  AlterIntegrator offset({AlterFrame::kWorld, false}, {MissedCycleKind::kHoldLast, 3}, start);
  offset.apply(step);
  EXPECT_TRUE(offset.miss());
  EXPECT_MATRIX_NEAR(offset.commanded().translation(), start.translation() + Eigen::Vector3d(0, 2, 0), 1e-12);
}

TEST(Alter, MissedCycleFaultsAfterN) {
  AlterIntegrator alter({AlterFrame::kWorld, true}, {MissedCycleKind::kFaultAfterN, 3}, Isometry3::Identity());
  EXPECT_TRUE(alter.miss());
  EXPECT_TRUE(alter.miss());
  alter.apply({});
  EXPECT_TRUE(alter.miss());
  EXPECT_TRUE(alter.miss());
  EXPECT_FALSE(alter.miss());
}

TEST(Alter, PolicyAndModeParsing) {
  EXPECT_FALSE((MissedCyclePolicy{MissedCycleKind::kFaultAfterN, 0}).check());
  EXPECT_FALSE((MissedCyclePolicy{MissedCycleKind::kFaultAfterN, 256}).check());
  EXPECT_THROW(AlterIntegrator({}, {MissedCycleKind::kFaultAfterN, 0}, Isometry3::Identity()), ContractError);
  EXPECT_EQ(*parseMissedCycleKind("hold"), MissedCycleKind::kHoldLast);
  auto bad = parseMissedCycleKind("panic");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("'panic'"), std::string::npos);
  EXPECT_EQ(*parseAlterMode("tool", false), (AlterMode{AlterFrame::kTool, false}));
  EXPECT_FALSE(parseAlterMode("base", true));
  EXPECT_EQ(toString(AlterMode{AlterFrame::kTool, false}), "tool non-cumulative");
}

// ---- codec (project-defined payload) ----

class AlterCodecTest : public ::testing::Test {
 protected:
  std::unique_ptr<AlterCodec> codec = makeProjectAlterCodec();
};

TEST_F(AlterCodecTest, HostMessagesRoundTrip) {
  AlterStart start;
  start.mode = {AlterFrame::kTool, false};
  start.cycle_period = std::chrono::microseconds(16000);
  start.missed = {MissedCycleKind::kHoldLast, 7};
  const Bytes bytes = codec->encode(HostMessage(start));
  EXPECT_EQ(bytes, (Bytes{0x0A, 0x02, 0x01, 0x01, 0x00, 0x80, 0x3E, 0x00, 0x00, 0x01, 0x07}));
  auto decoded = codec->decodeHost(bytes);
  ASSERT_TRUE(decoded) << decoded.message();
  const auto& back = std::get<AlterStart>(*decoded);
  EXPECT_EQ(back.mode, start.mode);
  EXPECT_EQ(back.cycle_period, start.cycle_period);
  EXPECT_EQ(back.missed, start.missed);

  EXPECT_EQ(codec->encode(HostMessage(PoseRequest{})), (Bytes{0x0A, 0x01, 0x01}));
  ASSERT_TRUE(std::holds_alternative<PoseRequest>(*codec->decodeHost(Bytes{0x0A, 0x01, 0x01})));
  const Bytes stop = codec->encode(HostMessage(AlterStop{StopReason::kEmergencyStop}));
  EXPECT_EQ(stop, (Bytes{0x0A, 0x04, 0x01, 0x02}));
  EXPECT_EQ(std::get<AlterStop>(*codec->decodeHost(stop)).reason, StopReason::kEmergencyStop);
}

TEST_F(AlterCodecTest, DecodesAHandWrittenCorrection) {
  // cycle 258, dx = 1.5 mm, dy = -0.0001 mm, dz = 0, rx = 0.01 deg, ry = -1 udeg, rz = 0.
  const Bytes bytes = {0x0A, 0x03, 0x01, 0x02, 0x01, 0x00, 0x00, 0x98, 0x3A, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0x00,
                       0x00, 0x00, 0x00, 0x10, 0x27, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0x00, 0x00, 0x00, 0x00};
  auto decoded = codec->decodeHost(bytes);
  ASSERT_TRUE(decoded) << decoded.message();
  const auto& received = std::get<ReceivedCorrection>(*decoded);
  EXPECT_EQ(received.cycle, 258u);
  EXPECT_MATRIX_NEAR(received.correction.translation, Eigen::Vector3d(1.5, -1e-4, 0), 1e-12);
  EXPECT_MATRIX_NEAR(received.correction.rotation, Eigen::Vector3d(degToRad(0.01), degToRad(-1e-6), 0), 1e-15);
}

TEST_F(AlterCodecTest, ControllerMessagesRoundTripWithinResolution) {
  for (int trial = 0; trial < 200; ++trial) {
    StatusMessage status;
    status.state = ControllerState::kAltering;
    status.fault = FaultCode::kJointLimit;
    status.cycle = static_cast<std::uint32_t>(test::rng()());
    status.missed_total = 12;
    status.world_from_flange = randomPose();
    for (double& joint : status.joints) joint = test::uniform(-4.0, 4.0);
    const Bytes bytes = codec->encode(ControllerMessage(status));
    ASSERT_EQ(bytes.size(), 61u);
    auto decoded = codec->decodeController(bytes);
    ASSERT_TRUE(decoded) << decoded.message();
    const auto& back = std::get<StatusMessage>(*decoded);
    EXPECT_EQ(back.state, status.state);
    EXPECT_EQ(back.fault, status.fault);
    EXPECT_EQ(back.cycle, status.cycle);
    EXPECT_EQ(back.missed_total, status.missed_total);
    EXPECT_MATRIX_NEAR(back.world_from_flange.translation(), status.world_from_flange.translation(),
                       codec->poseTranslationStep());
    // Three quantised angles: at most 3 half-steps of rotation error.
    EXPECT_LE(rotationDistance(back.world_from_flange.linear(), status.world_from_flange.linear()),
              2.0 * codec->poseRotationStep());
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(back.joints[j], status.joints[j], codec->poseRotationStep());
    // Re-encoding what was decoded gives the same bytes.
    EXPECT_EQ(codec->encode(ControllerMessage(back)), bytes);

    CycleMessage cycle;
    cycle.cycle = status.cycle;
    cycle.consecutive_missed = 2;
    cycle.world_from_flange = status.world_from_flange;
    const Bytes cycle_bytes = codec->encode(ControllerMessage(cycle));
    ASSERT_EQ(cycle_bytes.size(), 32u);
    const auto cycle_decoded = codec->decodeController(cycle_bytes);
    ASSERT_TRUE(cycle_decoded) << cycle_decoded.message();
    const auto& cycle_back = std::get<CycleMessage>(*cycle_decoded);
    EXPECT_EQ(cycle_back.cycle, cycle.cycle);
    EXPECT_EQ(cycle_back.consecutive_missed, 2);
    EXPECT_MATRIX_NEAR(cycle_back.world_from_flange.translation(), cycle.world_from_flange.translation(), 1e-4);
  }
}

TEST_F(AlterCodecTest, DecodeErrorsNameTheMessageAndField) {
  auto expectError = [](const auto& result, const std::string& text) {
    ASSERT_FALSE(result);
    EXPECT_NE(result.message().find(text), std::string::npos) << result.message();
  };
  expectError(codec->decodeHost(Bytes{0x0A, 0x01}), "too short");
  expectError(codec->decodeHost(Bytes{0x0B, 0x01, 0x01}), "LUN 11");
  expectError(codec->decodeHost(Bytes{0x0A, 0x01, 0x02}), "version 2");
  expectError(codec->decodeHost(Bytes{0x0A, 0x81, 0x01}), "STATUS is not a host message");
  expectError(codec->decodeHost(Bytes{0x0A, 0x04, 0x01}), "ALTER_STOP: 3 bytes, expected 4");
  expectError(codec->decodeHost(Bytes{0x0A, 0x04, 0x01, 0x09}), "ALTER_STOP: reason 9");
  expectError(codec->decodeHost(Bytes{0x0A, 0x02, 0x01, 0x02, 0x00, 0x80, 0x3E, 0x00, 0x00, 0x01, 0x07}), "frame 2");
  expectError(codec->decodeHost(Bytes{0x0A, 0x02, 0x01, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00, 0x01, 0x07}),
              "cycle period 16 us");
  expectError(codec->decodeHost(Bytes{0x0A, 0x02, 0x01, 0x00, 0x00, 0x80, 0x3E, 0x00, 0x00, 0x05, 0x07}),
              "missed-cycle policy 5");
  expectError(codec->decodeController(Bytes{0x0A, 0x03, 0x01}), "CORRECTION is not a controller message");
  Bytes status = codec->encode(ControllerMessage(StatusMessage{}));
  status[3] = 9;
  expectError(codec->decodeController(status), "STATUS: state 9");
  expectError(codec->decodeController(Bytes{0x0A, 0x82, 0x01, 0x00}), "CYCLE: 4 bytes, expected 32");
}

}  // namespace
}  // namespace seampilot::robot
