// The controller side of the link: a PUMA 761 with an ALTER port, simulated. It runs the
// DDCMP link, answers POSE_REQUEST / ALTER_START / ALTER_STOP, and while ALTER runs it is
// the clock: every cycle it applies the host's correction for the previous cycle (or its
// missed-cycle policy), solves the inverse kinematics, checks its own limits, and sends
// CYCLE with the new pose. The executed trajectory is kept and can be written to a file.
//
// poll() does everything that is due without blocking, so tests drive it on a ManualClock
// in simulated time; run() loops on a real clock for a thread or the seampilot-puma-sim
// process. InProcessRobot bundles a simulator with a mock line for "--simulator".
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "seampilot/robot/alter.h"
#include "seampilot/robot/alter_protocol.h"
#include "seampilot/robot/clock.h"
#include "seampilot/robot/ddcmp_link.h"
#include "seampilot/robot/mock_serial.h"
#include "seampilot/robot/puma_kinematics.h"

namespace seampilot::robot {

// A weld-ready pose: flange about (750, 190, 0) mm, pointing down, "left up noflip".
Joints defaultHomeJoints();

struct SimulatorOptions {
  PumaGeometry geometry = PumaGeometry::puma760();
  JointLimits limits = JointLimits::puma761();
  Joints initial_joints = defaultHomeJoints();
  Duration cycle_period = std::chrono::milliseconds(28);
  std::optional<MissedCyclePolicy> missed_override;  // play this policy whatever the host asks
  int host_watchdog_cycles = 36;                     // consecutive misses that fault with any policy
  double max_step = 10.0;                            // mm per cycle: the controller's own limit
  double max_rotation_step = 0.034906585039886591;   // rad per cycle (2 deg)
  double max_joint_step = 0.17453292519943295;       // rad per cycle on any joint (10 deg)
  double ignore_correction_rate = 0.0;               // corrections treated as not received (policy play)
  std::uint64_t seed = 1;
  ddcmp::LinkOptions link = alterLinkOptions();
  std::filesystem::path trajectory_log;  // written at the end of every ALTER and by writeTrajectoryLog()
  // A hardware controller's cycle is timer-exact; a thread's wake-up is not (up to ms on a VM
  // whose idle CPUs halt). On a real-time clock run() wakes this long before a tick and waits
  // out the rest on the clock, reading the line meanwhile. Zero: sleep to the tick itself.
  Duration tick_lead = std::chrono::microseconds(1500);

  [[nodiscard]] Status check() const;
};

struct ExecutedSample {
  double time = 0.0;  // s since the simulator started
  std::uint32_t cycle = 0;
  Isometry3 world_from_flange = Isometry3::Identity();
  Joints joints = Joints::Zero();
  double step = 0.0;           // mm moved in this cycle
  double rotation_step = 0.0;  // rad turned in this cycle
  bool missed = false;         // no (timely) correction: the policy decided
};

struct SimulatorCounters {
  std::uint64_t cycles = 0;
  std::uint64_t corrections_applied = 0;
  std::uint64_t missed = 0;
  std::uint64_t late_corrections = 0;  // arrived after their cycle had passed
  std::uint64_t bad_messages = 0;
  std::uint64_t alter_runs = 0;
  std::uint64_t faults = 0;
  std::uint64_t link_restarts = 0;
};

class PumaSimulator {
 public:
  PumaSimulator(Transport& transport, const Clock& clock, const SimulatorOptions& options,
                std::unique_ptr<AlterCodec> codec = makeProjectAlterCodec());

  // Reads what arrived, runs link and ALTER cycles that are due, writes the replies.
  void poll();
  // poll() in a loop, waiting on the line between events, until `stop` becomes true
  // (or the clock passes `until`).
  void run(const std::atomic<bool>& stop, TimePoint until = TimePoint::max());
  // A controller restart: ALTER ends without a fault report, the link starts over (STRT).
  void restart();

  [[nodiscard]] ControllerState state() const { return state_; }
  [[nodiscard]] FaultCode fault() const { return fault_; }
  [[nodiscard]] const Joints& joints() const { return joints_; }
  [[nodiscard]] Isometry3 pose() const { return kinematics_.forward(joints_); }
  [[nodiscard]] const PumaKinematics& kinematics() const { return kinematics_; }
  [[nodiscard]] const std::vector<ExecutedSample>& executed() const { return executed_; }
  [[nodiscard]] const SimulatorCounters& counters() const { return counters_; }
  [[nodiscard]] const ddcmp::Link& link() const { return link_; }
  [[nodiscard]] const std::string& lineError() const { return line_error_; }
  [[nodiscard]] const SimulatorOptions& options() const { return options_; }
  Status writeTrajectoryLog(const std::filesystem::path& path) const;

 private:
  void handle(const DecodedHostMessage& message, TimePoint now);
  void startAlter(const AlterStart& start, TimePoint now);
  void endAlter(FaultCode fault);
  void cycleTick(TimePoint now);
  void sendStatus();
  void sendCycle();
  void send(const Bytes& payload);
  void flush();
  [[nodiscard]] double secondsSinceStart(TimePoint now) const;

  Transport& transport_;
  const Clock& clock_;
  SimulatorOptions options_;
  std::unique_ptr<AlterCodec> codec_;
  PumaKinematics kinematics_;
  ArmConfiguration configuration_;
  ddcmp::Link link_;
  std::mt19937_64 rng_;
  TimePoint started_at_;
  bool link_started_ = false;
  std::string line_error_;

  ControllerState state_ = ControllerState::kIdle;
  FaultCode fault_ = FaultCode::kNone;
  Joints joints_;
  std::optional<AlterIntegrator> alter_;
  std::uint32_t cycle_ = 0;  // the last CYCLE sent
  TimePoint next_tick_{};
  std::optional<ReceivedCorrection> pending_;
  std::uint32_t missed_this_run_ = 0;
  std::vector<ExecutedSample> executed_;
  SimulatorCounters counters_;
};

// A simulator joined to the host through an in-memory line, for "--simulator" and tests.
// With simulated time every idle() call polls the simulator and advances the clock by
// `step`; in real time it polls and sleeps for `step`.
class InProcessRobot {
 public:
  InProcessRobot(const SimulatorOptions& options, bool simulated_time, const FaultConfig& host_to_controller = {},
                 const FaultConfig& controller_to_host = {}, std::uint64_t seed = 1,
                 Duration step = std::chrono::microseconds(250));

  [[nodiscard]] Transport& hostTransport() { return *host_; }
  [[nodiscard]] const Clock& clock() const { return *clock_; }
  [[nodiscard]] ManualClock* manualClock() { return manual_; }
  [[nodiscard]] PumaSimulator& simulator() { return *simulator_; }
  [[nodiscard]] MockSerialPair& line() { return *line_; }
  // The host's idle hook.
  [[nodiscard]] std::function<void()> idle();
  // Runs the simulator alone for `duration` (e.g. to let a fault play out).
  void runFor(Duration duration);

 private:
  std::unique_ptr<Clock> clock_;
  ManualClock* manual_ = nullptr;
  std::unique_ptr<MockSerialPair> line_;
  std::unique_ptr<Transport> host_;
  std::unique_ptr<Transport> controller_;
  std::unique_ptr<PumaSimulator> simulator_;
  Duration step_;
};

}  // namespace seampilot::robot
