// End to end in real time: the simulator plays the controller on a pseudo-terminal in its
// own thread; the host opens the slave path like a serial device and streams a weld path.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <thread>

#include "robot_test_support.h"
#include "seampilot/robot/alter_client.h"
#include "seampilot/robot/puma_simulator.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;

class PtySimulator {
 public:
  explicit PtySimulator(const SimulatorOptions& options) {
    auto pair = PtyPair::create();
    EXPECT_TRUE(pair) << pair.message();
    pty_ = std::move(*pair);
    simulator_ = std::make_unique<PumaSimulator>(pty_->master(), clock_, options);
    thread_ = std::thread([this] { simulator_->run(stop_); });
  }
  ~PtySimulator() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  const std::string& path() const { return pty_->slavePath(); }
  PumaSimulator& simulator() { return *simulator_; }

 private:
  SteadyClock clock_;
  std::unique_ptr<PtyPair> pty_;
  std::unique_ptr<PumaSimulator> simulator_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(PtyEndToEnd, WeldPathThroughThePtySimulator) {
  const auto log = test::tempDir() / "executed.txt";
  SimulatorOptions options;
  options.trajectory_log = log;
  PtySimulator pty(options);
  auto port = openSerialPort(pty.path(), SerialSettings{});
  ASSERT_TRUE(port) << port.message();
  SteadyClock clock;
  // Zero increment on a missed cycle: a loaded test machine may miss one; the closed loop
  // catches up on the path instead of faulting.
  SessionOptions session;
  session.missed = {MissedCycleKind::kZeroIncrement, 3};
  AlterClient client(**port, clock, session);
  ASSERT_TRUE(client.connect());
  auto status = client.readStatus();
  ASSERT_TRUE(status) << status.message();
  const auto path = test_support::weldPath(status->world_from_flange);
  MotionLimits limits;
  limits.max_speed = 100;
  limits.max_acceleration = 500;
  auto trajectory = PoseTrajectory::create(path, limits);
  ASSERT_TRUE(trajectory);
  TrajectoryStreamer streamer(*trajectory, 28ms);
  auto report = client.stream(streamer);
  ASSERT_TRUE(report) << report.message();
  pty.stop();  // the simulator's state is ours to read from here on

  const auto& executed = pty.simulator().executed();
  const auto deviation = test_support::deviationFromPath(path, executed);
  // Stated tolerance: every executed pose within 0.05 mm and 0.01 deg of the path (a missed
  // cycle on a loaded machine makes the catch-up cut a chord; without one it is ~1e-4 mm).
  EXPECT_LT(deviation.position, 0.05);
  EXPECT_LT(deviation.rotation, degToRad(0.01));
  EXPECT_LT((pty.simulator().pose().translation() - path.back().translation()).norm(), 0.01);
  EXPECT_LT(rotationDistance(pty.simulator().pose().linear(), path.back().linear()), degToRad(0.001));
  EXPECT_GT(executed.size(), 80u);

  // Cycle period as the simulator ran it (informational; the pty is not a real-time line).
  std::vector<double> error_ms;
  for (std::size_t i = 2; i < executed.size(); ++i) {
    error_ms.push_back(std::abs((executed[i].time - executed[i - 1].time) * 1e3 - 28.0));
  }
  std::sort(error_ms.begin(), error_ms.end());
  ASSERT_FALSE(error_ms.empty());
  std::cout << "pty cycles " << executed.size() << ", missed " << report->controller_missed << ", period error p50 "
            << error_ms[error_ms.size() / 2] << " ms, p99 " << error_ms[error_ms.size() * 99 / 100] << " ms, max "
            << error_ms.back() << " ms; deviation " << deviation.position << " mm\n";

  // The trajectory log was written when ALTER ended: a header and one line per cycle.
  std::ifstream in(log);
  ASSERT_TRUE(in) << log;
  std::string line;
  std::size_t data_lines = 0;
  while (std::getline(in, line)) data_lines += (!line.empty() && line[0] != '#');
  EXPECT_EQ(data_lines, executed.size());
}

}  // namespace
}  // namespace seampilot::robot
