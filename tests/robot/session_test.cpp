// Host session against the in-process simulator in simulated time: streaming, modes,
// stop, e-stop, watchdog, envelope, and the fault cases of issue 5.
#include <gtest/gtest.h>

#include "robot_test_support.h"
#include "seampilot/robot/alter_client.h"
#include "seampilot/robot/puma_simulator.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;
using test_support::deviationFromPath;
using test_support::PathDeviation;
using test_support::weldPath;

struct Rig {
  explicit Rig(const SessionOptions& session = {}, const SimulatorOptions& simulator = {},
               const FaultConfig& to_controller = {}, const FaultConfig& to_host = {}, std::uint64_t seed = 1)
      : robot(simulator, true, to_controller, to_host, seed), client(robot.hostTransport(), robot.clock(), session) {
    client.setIdle(robot.idle());
  }
  InProcessRobot robot;
  AlterClient client;
};

MotionLimits weldLimits() {
  MotionLimits limits;
  limits.max_speed = 60;
  limits.max_acceleration = 400;
  return limits;
}

TrajectoryStreamer streamerFor(const std::vector<Isometry3>& path, Duration period = 28ms) {
  auto trajectory = PoseTrajectory::create(path, weldLimits());
  EXPECT_TRUE(trajectory) << trajectory.message();
  return TrajectoryStreamer(*trajectory, period);
}

// No applied step may exceed the host envelope's limits (7 mm at 250 mm/s and 28 ms, 1 deg).
void expectWithinStepLimits(const PumaSimulator& simulator, const SafetyLimits& limits = {}) {
  const double step_limit = limits.translationStepLimit(28ms);
  for (const ExecutedSample& sample : simulator.executed()) {
    ASSERT_LE(sample.step, step_limit + 1e-3) << "cycle " << sample.cycle;
    ASSERT_LE(sample.rotation_step, limits.max_rotation_step + 1e-5) << "cycle " << sample.cycle;
  }
}

TEST(Session, ConnectsAndReadsThePose) {
  Rig rig;
  ASSERT_TRUE(rig.client.connect());
  auto status = rig.client.readStatus();
  ASSERT_TRUE(status) << status.message();
  EXPECT_EQ(status->state, ControllerState::kIdle);
  EXPECT_MATRIX_NEAR(status->world_from_flange.translation(), rig.robot.simulator().pose().translation(), 1e-4);
  EXPECT_LT(rotationDistance(status->world_from_flange.linear(), rig.robot.simulator().pose().linear()), 1e-6);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(status->joints[j], defaultHomeJoints()[j], 1e-6);
}

TEST(Session, ConnectTimesOutWithoutAController) {
  InProcessRobot robot(SimulatorOptions{}, true);
  AlterClient client(robot.hostTransport(), robot.clock(), SessionOptions{});
  client.setIdle([&] { robot.manualClock()->advance(1ms); });  // the simulator never runs
  const Status status = client.connect();
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("timed out after 5000 ms waiting for the controller to answer DDCMP start-up"),
            std::string::npos)
      << status.message();
  EXPECT_FALSE(client.readStatus());
}

TEST(Session, StreamsAWeldPathOntoThePath) {
  Rig rig;
  ASSERT_TRUE(rig.client.connect());
  const auto path = weldPath(rig.robot.simulator().pose());
  auto streamer = streamerFor(path);
  int callbacks = 0;
  StreamCallbacks callbacks_in;
  callbacks_in.on_cycle = [&](const CycleMessage&, double progress) {
    ++callbacks;
    EXPECT_GE(progress, 0.0);
    EXPECT_LE(progress, 1.0);
  };
  auto report = rig.client.stream(streamer, callbacks_in);
  ASSERT_TRUE(report) << report.message();
  const auto& simulator = rig.robot.simulator();
  EXPECT_EQ(simulator.state(), ControllerState::kIdle);
  EXPECT_EQ(report->controller_missed, 0u);
  const auto deviation = deviationFromPath(path, simulator.executed());
  // Fault-free: on the path within the wire resolution.
  EXPECT_LT(deviation.position, 0.01);
  EXPECT_LT(deviation.rotation, degToRad(0.001));
  EXPECT_LT((simulator.pose().translation() - path.back().translation()).norm(), 0.01);
  const double expected_cycles = streamer.trajectory().duration() / 0.028;
  EXPECT_NEAR(static_cast<double>(report->cycles), expected_cycles, 3.0);
  EXPECT_EQ(callbacks, static_cast<int>(report->cycles));
  expectWithinStepLimits(simulator);
  EXPECT_EQ(report->link.retransmissions, 0u);
}

TEST(Session, EveryAlterModeReachesTheTarget) {
  for (AlterFrame frame : {AlterFrame::kWorld, AlterFrame::kTool}) {
    for (bool cumulative : {true, false}) {
      SessionOptions options;
      options.mode = {frame, cumulative};
      Rig rig(options);
      ASSERT_TRUE(rig.client.connect());
      const Isometry3 start = rig.robot.simulator().pose();
      Correction step;
      step.translation = {15, -10, 25};
      step.rotation = {0, degToRad(5), degToRad(-3)};
      auto jog = jogTrajectory(start, AlterFrame::kTool, step, weldLimits());
      ASSERT_TRUE(jog);
      TrajectoryStreamer streamer(*jog, 28ms);
      auto report = rig.client.stream(streamer);
      ASSERT_TRUE(report) << toString(options.mode) << ": " << report.message();
      const Isometry3 target = jogTarget(start, AlterFrame::kTool, step);
      EXPECT_MATRIX_NEAR(rig.robot.simulator().pose().matrix(), target.matrix(), 1e-3) << toString(options.mode);
      expectWithinStepLimits(rig.robot.simulator());
    }
  }
}

TEST(Session, RequestedStopDeceleratesAndEndsCleanly) {
  Rig rig;
  ASSERT_TRUE(rig.client.connect());
  const auto path = weldPath(rig.robot.simulator().pose());
  auto streamer = streamerFor(path);
  StreamCallbacks callbacks;
  callbacks.on_cycle = [&](const CycleMessage& cycle, double) {
    if (cycle.cycle == 60) rig.client.requestStop();
  };
  auto report = rig.client.stream(streamer, callbacks);
  ASSERT_TRUE(report) << report.message();
  EXPECT_TRUE(report->stopped_early);
  EXPECT_EQ(rig.robot.simulator().state(), ControllerState::kIdle);
  // Stopped on the path, short of its end.
  EXPECT_GT((rig.robot.simulator().pose().translation() - path.back().translation()).norm(), 50.0);
  EXPECT_LT(deviationFromPath(path, rig.robot.simulator().executed()).position, 0.01);
}

TEST(Session, EmergencyStopHoldsAndEndsAlter) {
  Rig rig;
  ASSERT_TRUE(rig.client.connect());
  auto streamer = streamerFor(weldPath(rig.robot.simulator().pose()));
  StreamCallbacks callbacks;
  std::optional<Isometry3> pose_at_estop;
  callbacks.on_cycle = [&](const CycleMessage& cycle, double) {
    if (cycle.cycle == 40) {
      rig.client.envelope().emergencyStop("operator");
      pose_at_estop = rig.robot.simulator().pose();
    }
  };
  auto report = rig.client.stream(streamer, callbacks);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("emergency stop: operator"), std::string::npos) << report.message();
  EXPECT_EQ(rig.robot.simulator().state(), ControllerState::kIdle);
  ASSERT_TRUE(pose_at_estop);
  // The correction already sent for cycle 40 was the last motion.
  EXPECT_LT((rig.robot.simulator().pose().translation() - pose_at_estop->translation()).norm(), 7.0);
  const Isometry3 stopped = rig.robot.simulator().pose();
  rig.robot.runFor(1s);
  EXPECT_MATRIX_NEAR(rig.robot.simulator().pose().matrix(), stopped.matrix(), 0.0);
  // Latched until reset.
  auto again = rig.client.stream(streamer);
  ASSERT_FALSE(again);
  EXPECT_NE(again.message().find("safety envelope stopped"), std::string::npos);
}

// A source that stalls (a frozen GUI): the watchdog stops after K cycles of holds.
class StallingSource final : public MotionSource {
 public:
  explicit StallingSource(int good_cycles) : good_cycles_(good_cycles) {}
  std::optional<Isometry3> next(const Isometry3& current) override {
    if (cycle_++ >= good_cycles_) return std::nullopt;
    Isometry3 target = current;
    target.translation().x() += 2.0;
    return target;
  }
  [[nodiscard]] bool finished() const override { return false; }
  void requestStop() override {}
  [[nodiscard]] double progress() const override { return 0.0; }

 private:
  int good_cycles_;
  int cycle_ = 0;
};

TEST(Session, WatchdogStopsAStalledHost) {
  SessionOptions options;
  options.safety.watchdog_cycles = 3;
  Rig rig(options);
  ASSERT_TRUE(rig.client.connect());
  const double x0 = rig.robot.simulator().pose().translation().x();
  StallingSource source(10);
  auto report = rig.client.stream(source);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("watchdog: the host supplied no correction for 3 consecutive cycles"),
            std::string::npos)
      << report.message();
  EXPECT_EQ(rig.robot.simulator().state(), ControllerState::kIdle);
  EXPECT_NEAR(rig.robot.simulator().pose().translation().x(), x0 + 20.0, 1e-3);  // no motion while stalled
}

TEST(Session, EnvelopeStopsAPathLeavingTheWorkspace) {
  SessionOptions options;
  options.safety.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(0, -500, -500), Eigen::Vector3d(1000, 300, 500));
  Rig rig(options);
  ASSERT_TRUE(rig.client.connect());
  const Isometry3 start = rig.robot.simulator().pose();  // y = 190: the path leaves at y = 300
  auto streamer = streamerFor(weldPath(start));
  auto report = rig.client.stream(streamer);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("flange would leave the workspace box"), std::string::npos) << report.message();
  EXPECT_LE(rig.robot.simulator().pose().translation().y(), 300.0);
  EXPECT_EQ(rig.robot.simulator().state(), ControllerState::kIdle);
}

TEST(Session, ControllerRefusesAnotherCyclePeriod) {
  SessionOptions options;
  options.cycle_period = 16ms;
  Rig rig(options);
  ASSERT_TRUE(rig.client.connect());
  auto streamer = streamerFor(weldPath(rig.robot.simulator().pose()), 16ms);
  auto report = rig.client.stream(streamer);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("refused ALTER_START"), std::string::npos) << report.message();
  EXPECT_NE(report.message().find("check the cycle period"), std::string::npos);
}

// ---- faults ----

void streamWithFaults(const FaultConfig& faults, std::uint64_t seed, bool* completed, PathDeviation* deviation,
                      std::string* error) {
  Rig rig(SessionOptions{}, SimulatorOptions{}, faults, faults, seed);
  ASSERT_TRUE(rig.client.connect());
  const auto path = weldPath(rig.robot.simulator().pose());
  auto streamer = streamerFor(path);
  auto report = rig.client.stream(streamer);
  *completed = report.isOk();
  *error = report.message();
  *deviation = deviationFromPath(path, rig.robot.simulator().executed());
  expectWithinStepLimits(rig.robot.simulator());
  if (report) {
    EXPECT_LT((rig.robot.simulator().pose().translation() - path.back().translation()).norm(), 0.01);
    EXPECT_GT(report->link.retransmissions + report->link.naks_received, 0u);
  } else {
    // A safe stop: the controller is not altering any more.
    rig.robot.runFor(2s);
    EXPECT_NE(rig.robot.simulator().state(), ControllerState::kAltering);
  }
}

TEST(SessionFaults, BitErrorsAtOneInAThousand) {
  FaultConfig noisy;
  noisy.bit_error_rate = 1e-3;
  noisy.delay = 500us;
  int completed_runs = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    bool completed = false;
    PathDeviation deviation;
    std::string error;
    streamWithFaults(noisy, seed, &completed, &deviation, &error);
    if (completed) {
      ++completed_runs;
      // Missed cycles delay the path; catch-up cuts chords of at most a few mm of seam.
      EXPECT_LT(deviation.position, 0.05) << "seed " << seed;
    } else {
      EXPECT_FALSE(error.empty());
      std::cout << "seed " << seed << " safe stop: " << error << "\n";
    }
  }
  EXPECT_GE(completed_runs, 3);
}

TEST(SessionFaults, DroppedBytes) {
  FaultConfig lossy;
  lossy.drop_rate = 1e-3;
  lossy.delay = 500us;
  bool completed = false;
  PathDeviation deviation;
  std::string error;
  streamWithFaults(lossy, 7, &completed, &deviation, &error);
  ASSERT_TRUE(completed) << error;
  EXPECT_LT(deviation.position, 0.05);
}

TEST(SessionFaults, LateRepliesFaultTheControllerAfterN) {
  FaultConfig late;
  late.delay = 40ms;  // every correction arrives after its cycle (28 ms)
  Rig rig(SessionOptions{}, SimulatorOptions{}, late, {}, 1);
  ASSERT_TRUE(rig.client.connect());
  const Isometry3 start = rig.robot.simulator().pose();
  auto streamer = streamerFor(weldPath(start));
  auto report = rig.client.stream(streamer);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("controller fault during ALTER"), std::string::npos) << report.message();
  EXPECT_NE(report.message().find("missed cycles (policy fault)"), std::string::npos) << report.message();
  EXPECT_EQ(rig.robot.simulator().state(), ControllerState::kFault);
  EXPECT_GT(rig.robot.simulator().counters().late_corrections, 0u);
  // Nothing was applied: the robot never moved.
  EXPECT_MATRIX_NEAR(rig.robot.simulator().pose().matrix(), start.matrix(), 1e-9);
}

TEST(SessionFaults, SlowButInTimeRepliesAreFine) {
  FaultConfig slow;
  slow.delay = 8ms;
  slow.jitter = 4ms;
  Rig rig(SessionOptions{}, SimulatorOptions{}, slow, slow, 1);
  ASSERT_TRUE(rig.client.connect());
  const auto path = weldPath(rig.robot.simulator().pose());
  auto streamer = streamerFor(path);
  auto report = rig.client.stream(streamer);
  ASSERT_TRUE(report) << report.message();
  EXPECT_EQ(report->controller_missed, 0u);
  EXPECT_NEAR(static_cast<double>(report->cycles), streamer.trajectory().duration() / 0.028, 3.0);
  EXPECT_LT((rig.robot.simulator().pose().translation() - path.back().translation()).norm(), 0.01);
  EXPECT_LT(deviationFromPath(path, rig.robot.simulator().executed()).position, 0.01);
}

TEST(SessionFaults, DisconnectMidStreamStopsBothEnds) {
  Rig rig;
  ASSERT_TRUE(rig.client.connect());
  auto streamer = streamerFor(weldPath(rig.robot.simulator().pose()));
  StreamCallbacks callbacks;
  callbacks.on_cycle = [&](const CycleMessage& cycle, double) {
    if (cycle.cycle == 50) rig.robot.line().disconnect();
  };
  auto report = rig.client.stream(streamer, callbacks);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("serial line lost: mock A: disconnected"), std::string::npos) << report.message();
  rig.robot.runFor(100ms);
  EXPECT_EQ(rig.robot.simulator().state(), ControllerState::kFault);
  EXPECT_EQ(rig.robot.simulator().fault(), FaultCode::kLinkLost);
  const Isometry3 stopped = rig.robot.simulator().pose();
  rig.robot.runFor(1s);
  EXPECT_MATRIX_NEAR(rig.robot.simulator().pose().matrix(), stopped.matrix(), 0.0);
  expectWithinStepLimits(rig.robot.simulator());
}

TEST(SessionFaults, ControllerRestartEndsTheStreamAndReconnects) {
  Rig rig;
  ASSERT_TRUE(rig.client.connect());
  auto streamer = streamerFor(weldPath(rig.robot.simulator().pose()));
  StreamCallbacks callbacks;
  callbacks.on_cycle = [&](const CycleMessage& cycle, double) {
    if (cycle.cycle == 30) rig.robot.simulator().restart();
  };
  auto report = rig.client.stream(streamer, callbacks);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("the controller restarted the link"), std::string::npos) << report.message();
  EXPECT_EQ(rig.robot.simulator().state(), ControllerState::kIdle);
  // Clean recovery: connect again and read the pose where the robot stopped.
  ASSERT_TRUE(rig.client.connect());
  auto status = rig.client.readStatus();
  ASSERT_TRUE(status) << status.message();
  EXPECT_EQ(status->state, ControllerState::kIdle);
  EXPECT_MATRIX_NEAR(status->world_from_flange.translation(), rig.robot.simulator().pose().translation(), 1e-4);
  // And stream again from there.
  auto rest = streamerFor(weldPath(rig.robot.simulator().pose(), 10));
  EXPECT_TRUE(rig.client.stream(rest));
}

TEST(SessionFaults, MissedCyclePoliciesPlayedByTheSimulator) {
  for (MissedCycleKind kind : {MissedCycleKind::kZeroIncrement, MissedCycleKind::kHoldLast}) {
    SimulatorOptions simulator;
    simulator.ignore_correction_rate = 0.1;
    simulator.missed_override = MissedCyclePolicy{kind, 3};
    Rig rig(SessionOptions{}, simulator);
    ASSERT_TRUE(rig.client.connect());
    const auto path = weldPath(rig.robot.simulator().pose());
    auto streamer = streamerFor(path);
    auto report = rig.client.stream(streamer);
    ASSERT_TRUE(report) << toString(kind) << ": " << report.message();
    EXPECT_GT(report->controller_missed, 5u) << toString(kind);
    EXPECT_LT((rig.robot.simulator().pose().translation() - path.back().translation()).norm(), 0.01);
    const auto deviation = deviationFromPath(path, rig.robot.simulator().executed());
    // Zero increment waits on the path; hold-last overshoots by one cycle's step at most
    // (about 2 mm at 60 mm/s) before the closed loop pulls back.
    EXPECT_LT(deviation.position, kind == MissedCycleKind::kZeroIncrement ? 0.05 : 2.5) << toString(kind);
    expectWithinStepLimits(rig.robot.simulator());
  }
  SimulatorOptions faulting;
  faulting.ignore_correction_rate = 0.6;
  faulting.missed_override = MissedCyclePolicy{MissedCycleKind::kFaultAfterN, 3};
  Rig rig(SessionOptions{}, faulting);
  ASSERT_TRUE(rig.client.connect());
  auto streamer = streamerFor(weldPath(rig.robot.simulator().pose()));
  auto report = rig.client.stream(streamer);
  ASSERT_FALSE(report);
  EXPECT_NE(report.message().find("missed cycles (policy fault)"), std::string::npos) << report.message();
  expectWithinStepLimits(rig.robot.simulator());
}

}  // namespace
}  // namespace seampilot::robot
