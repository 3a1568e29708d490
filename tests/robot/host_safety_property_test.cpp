// Host-level safety property (issue 8, item 5): the real host stack (AlterClient, motion
// streaming, limitStep, SafetyEnvelope, ALTER codec, DDCMP link) streams randomised jog,
// path and absurd commands to the in-process PUMA simulator over the mock serial line,
// while faults are injected on the wire (bit errors, dropped bytes, delays, duplicates,
// disconnects, controller restarts, e-stops), in simulated time, for 100,000 controller
// cycles split into randomised episodes. Checked:
//   - every correction the controller decodes for the cycle it is in (a codec wrapper on
//     the controller side sees it before the simulator applies it) keeps the flange in the
//     workspace box and within the per-cycle translation, speed and rotation limits, and
//     so does every cycle the simulator executes;
//   - every injected fault ends in a safe stop (the stream returns an error naming the
//     cause, and the controller is out of ALTER within a bounded time) or a recovery
//     (corrections are applied again within a bounded number of cycles, or the run ends
//     cleanly); after a stop the host reconnects and reads the pose (unless the line is cut);
//   - no hang: simulated time per episode is bounded.
// The simulator's own limits are opened up so that it applies whatever the host sends: the
// host's envelope is the only guard under test. HostSafetyProperty.CheckerCatchesAWeakenedEnvelope
// runs the same episodes with the host's limits weakened (the mutation check) and requires
// the checker to report violations.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "seampilot/robot/alter_client.h"
#include "seampilot/robot/mock_serial.h"
#include "seampilot/robot/puma_simulator.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;

constexpr Duration kPeriod = 28ms;
constexpr Duration kIdleStep = 1ms;  // simulated time per idle call of the host
// A fault must be resolved (stop or recovery) within this many cycles after it ends: the
// simulator's host watchdog (36 cycles) plus the host's silence limit (10) and a margin.
constexpr int kResolveCycles = 60;

double logUniform(double low, double high) {
  return std::exp(test::uniform(std::log(low), std::log(high)));
}
bool chance(double p) {
  return test::uniform(0.0, 1.0) < p;
}
int uniformInt(int low, int high) {  // inclusive
  return low + static_cast<int>(test::rng()() % static_cast<std::uint64_t>(high - low + 1));
}
Eigen::Vector3d randomDirection() {
  Eigen::Vector3d v(test::gaussian(1.0), test::gaussian(1.0), test::gaussian(1.0));
  return v.norm() > 1e-9 ? Eigen::Vector3d(v.normalized()) : Eigen::Vector3d::UnitX();
}
Isometry3 moved(const Isometry3& pose, const Eigen::Vector3d& translation, const Eigen::Vector3d& rotation) {
  Isometry3 out = pose;
  out.translation() += translation;
  if (rotation.norm() > 0) out.linear() = Eigen::AngleAxisd(rotation.norm(), rotation.normalized()) * pose.linear();
  return out;
}

// ---- what the controller receives ----

struct Violations {
  std::uint64_t count = 0;
  std::vector<std::string> first;
  void add(const std::string& what) {
    ++count;
    if (first.size() < 8) first.push_back(what);
  }
};

// Checks corrections as the controller decodes them, against the reference limits.
class ReceivedChecker {
 public:
  ReceivedChecker(const SafetyLimits& limits, const AlterMode& mode, const AlterCodec& codec, Violations& violations)
      : limits_(limits), mode_(mode), violations_(violations) {
    step_limit_ = limits.translationStepLimit(kPeriod);
    // The host computes from decoded poses and the wire rounds the correction; a
    // non-cumulative offset of up to ~3 m turns the pose's angle resolution into mm.
    translation_tolerance_ = 4 * (codec.correctionTranslationStep() + codec.poseTranslationStep()) +
                             3000.0 * 4 * codec.poseRotationStep() + 1e-9;
    rotation_tolerance_ = 4 * (codec.correctionRotationStep() + codec.poseRotationStep()) + 1e-12;
  }
  void attach(const PumaSimulator* simulator) { simulator_ = simulator; }

  void received(const DecodedHostMessage& message) {
    const auto* correction = std::get_if<ReceivedCorrection>(&message);
    if (!correction || !simulator_ || simulator_->state() != ControllerState::kAltering) return;
    const std::vector<ExecutedSample>& executed = simulator_->executed();
    if (executed.empty() || correction->cycle != executed.back().cycle) return;  // late: the simulator drops it
    for (; scanned_ < executed.size(); ++scanned_) {
      if (executed[scanned_].cycle == 0) run_start_ = scanned_;
    }
    ++checked_;
    const Isometry3& current = executed.back().world_from_flange;
    const Isometry3& start = executed[run_start_].world_from_flange;
    if (!correction->correction.translation.allFinite() || !correction->correction.rotation.allFinite()) {
      violations_.add("received a non-finite correction");
      return;
    }
    const Isometry3 predicted = poseAfter(mode_, correction->correction, current, start);
    const double step = (predicted.translation() - current.translation()).norm();
    const double rotation = rotationDistance(predicted.linear(), current.linear());
    const double speed = step / toSeconds(kPeriod);
    largest_step_ratio_ = std::max(largest_step_ratio_, step / step_limit_);
    largest_rotation_ratio_ = std::max(largest_rotation_ratio_, rotation / limits_.max_rotation_step);
    const std::string where = "cycle " + std::to_string(correction->cycle) + " (" + toString(mode_) + ")";
    if (step > limits_.max_step + translation_tolerance_) {
      violations_.add(where + ": step " + std::to_string(step) + " mm > " + std::to_string(limits_.max_step));
    }
    if (speed > limits_.max_speed + translation_tolerance_ / toSeconds(kPeriod)) {
      violations_.add(where + ": speed " + std::to_string(speed) + " mm/s > " + std::to_string(limits_.max_speed));
    }
    if (rotation > limits_.max_rotation_step + rotation_tolerance_) {
      violations_.add(where + ": rotation step " + std::to_string(rotation) + " rad > " +
                      std::to_string(limits_.max_rotation_step));
    }
    if (limits_.workspace.exteriorDistance(predicted.translation()) > translation_tolerance_) {
      violations_.add(where + ": flange would be " +
                      std::to_string(limits_.workspace.exteriorDistance(predicted.translation())) +
                      " mm outside the box");
    }
  }

  [[nodiscard]] std::uint64_t checked() const { return checked_; }
  [[nodiscard]] double largestStepRatio() const { return largest_step_ratio_; }
  [[nodiscard]] double largestRotationRatio() const { return largest_rotation_ratio_; }
  [[nodiscard]] double translationTolerance() const { return translation_tolerance_; }
  [[nodiscard]] double rotationTolerance() const { return rotation_tolerance_; }
  [[nodiscard]] double stepLimit() const { return step_limit_; }

 private:
  SafetyLimits limits_;
  AlterMode mode_;
  Violations& violations_;
  const PumaSimulator* simulator_ = nullptr;
  double step_limit_ = 0, translation_tolerance_ = 0, rotation_tolerance_ = 0;
  double largest_step_ratio_ = 0, largest_rotation_ratio_ = 0;
  std::size_t scanned_ = 0, run_start_ = 0;
  std::uint64_t checked_ = 0;
};

// The project codec, reporting every host message the controller decodes.
class CheckingCodec final : public AlterCodec {
 public:
  explicit CheckingCodec(ReceivedChecker& checker) : inner_(makeProjectAlterCodec()), checker_(checker) {}
  [[nodiscard]] std::string name() const override { return inner_->name(); }
  [[nodiscard]] Bytes encode(const HostMessage& message) const override { return inner_->encode(message); }
  [[nodiscard]] Bytes encode(const ControllerMessage& message) const override { return inner_->encode(message); }
  [[nodiscard]] Result<DecodedHostMessage> decodeHost(std::span<const std::uint8_t> bytes) const override {
    auto decoded = inner_->decodeHost(bytes);
    if (decoded) checker_.received(*decoded);
    return decoded;
  }
  [[nodiscard]] Result<ControllerMessage> decodeController(std::span<const std::uint8_t> bytes) const override {
    return inner_->decodeController(bytes);
  }
  [[nodiscard]] double correctionTranslationStep() const override { return inner_->correctionTranslationStep(); }
  [[nodiscard]] double correctionRotationStep() const override { return inner_->correctionRotationStep(); }
  [[nodiscard]] double poseTranslationStep() const override { return inner_->poseTranslationStep(); }
  [[nodiscard]] double poseRotationStep() const override { return inner_->poseRotationStep(); }

 private:
  std::unique_ptr<AlterCodec> inner_;
  ReceivedChecker& checker_;
};

// ---- commands ----

// Random targets each cycle: small steps, pushes toward and through the box's walls,
// absurd jumps and turns, NaN and infinity, and runs of cycles with nothing (watchdog).
class RandomTargetSource final : public MotionSource {
 public:
  explicit RandomTargetSource(int cycles)
      : cycles_(cycles),
        p_push_(test::uniform(0.0, 0.3)),
        p_absurd_(chance(0.5) ? 0.0 : logUniform(1e-3, 0.05)),
        p_nan_(chance(0.6) ? 0.0 : logUniform(1e-3, 0.03)),
        p_miss_(chance(0.4) ? 0.0 : logUniform(1e-3, 0.1)),
        push_direction_(randomDirection()) {}

  std::optional<Isometry3> next(const Isometry3& current) override {
    ++cycle_;
    if (stopping_ && ++stop_cycles_ > 3) finished_ = true;
    if (cycle_ >= cycles_) finished_ = true;
    if (misses_left_ > 0) {
      --misses_left_;
      return std::nullopt;
    }
    if (chance(p_miss_)) {
      misses_left_ = uniformInt(0, 5);
      return std::nullopt;
    }
    if (chance(p_nan_)) {
      Isometry3 bad = current;
      bad.translation().x() =
          chance(0.5) ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity();
      return bad;
    }
    if (chance(p_absurd_)) {
      return moved(current, randomDirection() * logUniform(1e2, 1e7), randomDirection() * test::uniform(0.0, 3.1));
    }
    if (chance(p_push_)) return moved(current, push_direction_ * test::uniform(1.0, 500.0), Eigen::Vector3d::Zero());
    return moved(current, randomDirection() * test::uniform(0.0, 12.0), randomDirection() * test::uniform(0.0, 0.03));
  }
  [[nodiscard]] bool finished() const override { return finished_; }
  void requestStop() override { stopping_ = true; }
  [[nodiscard]] double progress() const override { return std::min(1.0, double(cycle_) / cycles_); }

 private:
  int cycles_, cycle_ = 0, misses_left_ = 0, stop_cycles_ = 0;
  double p_push_, p_absurd_, p_nan_, p_miss_;
  Eigen::Vector3d push_direction_;
  bool stopping_ = false, finished_ = false;
};

// ---- faults ----

enum class FaultKind { kBitErrors, kDrops, kDelay, kDuplicates, kDisconnect, kRestart, kEmergencyStop, kStopRequest };
const char* name(FaultKind kind) {
  switch (kind) {
    case FaultKind::kBitErrors:
      return "bit errors";
    case FaultKind::kDrops:
      return "dropped bytes";
    case FaultKind::kDelay:
      return "delays / late replies";
    case FaultKind::kDuplicates:
      return "duplicated bytes";
    case FaultKind::kDisconnect:
      return "disconnect mid-stream";
    case FaultKind::kRestart:
      return "controller restart";
    case FaultKind::kEmergencyStop:
      return "operator e-stop";
    case FaultKind::kStopRequest:
      return "operator stop request";
  }
  return "?";
}

struct Fault {
  FaultKind kind = FaultKind::kBitErrors;
  Duration onset{};  // since the episode started
  Duration end{};    // == onset for an event
  bool to_controller = true, to_host = true;
  FaultConfig config;
  bool started = false, ended = false;
  Duration started_at{}, ended_at{};
};

struct Stats {
  std::uint64_t cycles = 0, episodes = 0, completed = 0, stopped = 0, connect_failures = 0, refused_commands = 0;
  std::uint64_t reconnected = 0, corrections_checked = 0, samples_checked = 0, extrapolated_outside_box = 0;
  std::map<std::string, std::uint64_t> injected, recovered, stopped_by, stop_causes;
  int worst_resolve_cycles = 0, worst_controller_stop_cycles = 0;
  double largest_step_ratio = 0, largest_rotation_ratio = 0;
  double worst_episode_seconds = 0;
};

struct HangError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string stopCause(const std::string& message) {
  const std::pair<const char*, const char*> causes[] = {
      {"emergency stop", "e-stop"},
      {"watchdog", "host watchdog"},
      {"safety", "envelope"},
      {"serial line lost", "line lost"},
      {"restarted the link", "controller restart"},
      {"DDCMP link halted", "link halted"},
      {"went silent", "controller silent"},
      {"controller fault", "controller fault"},
      {"ended ALTER", "controller ended ALTER"},
      {"refused ALTER_START", "start refused"},
      {"timed out", "timeout"},
  };
  for (const auto& [phrase, cause] : causes) {
    if (message.find(phrase) != std::string::npos) return cause;
  }
  return "";
}

// What the host's session is configured with: the reference limits, or (mutation check)
// weakened ones.
enum class Weakening { kNone, kStep, kSpeed, kRotation, kBox };

struct Cell {
  Cell(const SessionOptions& session, const SimulatorOptions& simulator_options, ReceivedChecker& checker,
       std::uint64_t seed)
      : line(clock, seed),
        host(line.takeA()),
        controller(line.takeB()),
        simulator(*controller, clock, simulator_options, std::make_unique<CheckingCodec>(checker)),
        client(*host, clock, session) {
    checker.attach(&simulator);
  }
  ManualClock clock;
  MockSerialPair line;
  std::unique_ptr<Transport> host, controller;
  PumaSimulator simulator;
  AlterClient client;
};

// One randomised episode: fresh cell, random limits, mode, policy, command and faults.
void runEpisode(Stats& stats, Violations& violations, Weakening weakening, std::uint64_t seed) {
  const Isometry3 home = PumaKinematics(PumaGeometry::puma760(), JointLimits::puma761()).forward(defaultHomeJoints());
  SafetyLimits limits;
  const Eigen::Vector3d low(test::uniform(80, 400), test::uniform(80, 400), test::uniform(60, 300));
  const Eigen::Vector3d high(test::uniform(80, 400), test::uniform(80, 400), test::uniform(60, 300));
  limits.workspace = Eigen::AlignedBox3d(home.translation() - low, home.translation() + high);
  limits.max_step = test::uniform(2.0, 8.0);
  limits.max_speed = test::uniform(80.0, 250.0);
  limits.max_rotation_step = degToRad(test::uniform(0.3, 1.5));
  limits.watchdog_cycles = uniformInt(2, 5);

  SessionOptions session;
  session.cycle_period = kPeriod;
  session.mode.frame = chance(0.5) ? AlterFrame::kWorld : AlterFrame::kTool;
  session.mode.cumulative = chance(0.5);
  session.missed.kind = static_cast<MissedCycleKind>(uniformInt(0, 2));
  session.missed.fault_after = uniformInt(1, 5);
  session.safety = limits;
  switch (weakening) {
    case Weakening::kNone:
      break;
    case Weakening::kStep:
      session.safety.max_step *= 2.5;
      session.safety.max_speed = 1e4;
      break;
    case Weakening::kSpeed:
      session.safety.max_speed *= 2.5;
      session.safety.max_step = 1e3;
      break;
    case Weakening::kRotation:
      session.safety.max_rotation_step *= 2.5;
      break;
    case Weakening::kBox:
      session.safety.workspace = Eigen::AlignedBox3d(limits.workspace.min() - Eigen::Vector3d::Constant(100),
                                                     limits.workspace.max() + Eigen::Vector3d::Constant(100));
      break;
  }

  SimulatorOptions simulator;
  simulator.cycle_period = kPeriod;
  simulator.seed = seed;
  simulator.max_step = 1e4;  // the host's envelope is the guard under test
  simulator.max_rotation_step = 3.0;
  simulator.max_joint_step = 3.0;

  const auto codec = makeProjectAlterCodec();
  ReceivedChecker checker(limits, session.mode, *codec, violations);
  Cell cell(session, simulator, checker, seed);
  const TimePoint t0 = cell.clock.now();
  const double step_limit = limits.translationStepLimit(kPeriod);

  // The command.
  std::unique_ptr<MotionSource> source;
  std::optional<PoseTrajectory> trajectory;
  int planned_cycles = 0;
  const int command = uniformInt(0, 2);
  if (command == 2) {
    planned_cycles = uniformInt(20, 400);
    source = std::make_unique<RandomTargetSource>(planned_cycles);
  } else {
    MotionLimits motion;
    motion.max_speed = logUniform(10.0, 400.0);  // above the envelope's speed now and then: limitStep caps it
    motion.max_acceleration = logUniform(100.0, 5000.0);
    motion.max_rotation_speed = logUniform(0.05, 2.0);
    Result<PoseTrajectory> made = Status::error("none");
    if (command == 0) {  // a path of a few waypoints, sometimes leaving the box
      std::vector<Isometry3> waypoints{home};
      const int n = uniformInt(1, 4);
      for (int i = 0; i < n; ++i) {
        const double reach = chance(0.2) ? 600.0 : 150.0;
        waypoints.push_back(moved(waypoints.back(), randomDirection() * test::uniform(0.0, reach),
                                  randomDirection() * degToRad(test::uniform(0.0, 20.0))));
      }
      made = PoseTrajectory::create(waypoints, motion);
    } else {  // a jog: sensible, absurd or not a number
      Correction jog;
      const int kind = uniformInt(0, 9);
      jog.translation = randomDirection() * (kind < 6 ? test::uniform(0.0, 100.0) : logUniform(1e3, 1e7));
      jog.rotation = randomDirection() * (kind < 6 ? degToRad(test::uniform(0.0, 20.0)) : test::uniform(0.0, 10.0));
      if (kind == 9) jog.translation.y() = std::numeric_limits<double>::quiet_NaN();
      made = jogTrajectory(home, chance(0.5) ? AlterFrame::kWorld : AlterFrame::kTool, jog, motion);
    }
    if (!made) {
      // Refused before anything reaches the line; the message must say why.
      EXPECT_FALSE(made.message().empty());
      ++stats.refused_commands;
      return;
    }
    trajectory = *made;
    planned_cycles = static_cast<int>(std::min(2000.0, trajectory->duration() / toSeconds(kPeriod))) + 40;
    source = std::make_unique<TrajectoryStreamer>(*trajectory, kPeriod);
  }

  // The faults, timed from the episode's start (connect takes a few ms).
  std::vector<Fault> faults;
  const auto at = [&](double cycles) { return std::chrono::duration_cast<Duration>(kPeriod * cycles); };
  const auto random_onset = [&] { return at(test::uniform(0.0, std::min(planned_cycles, 400))); };
  auto add_burst = [&](FaultKind kind, FaultConfig config) {
    Fault fault;
    fault.kind = kind;
    fault.onset = random_onset();
    fault.end = fault.onset + at(logUniform(1.0, 120.0));
    const int direction = uniformInt(0, 2);
    fault.to_controller = direction != 2;
    fault.to_host = direction != 1;
    fault.config = config;
    faults.push_back(fault);
  };
  if (chance(0.35)) {
    FaultConfig c;
    c.bit_error_rate = logUniform(1e-4, 3e-3);
    add_burst(FaultKind::kBitErrors, c);
  }
  if (chance(0.25)) {
    FaultConfig c;
    c.drop_rate = logUniform(1e-4, 1e-2);
    add_burst(FaultKind::kDrops, c);
  }
  if (chance(0.25)) {
    FaultConfig c;
    c.delay = at(logUniform(0.05, 2.5));  // up to 70 ms: later than the cycle
    c.jitter = at(test::uniform(0.0, 0.4));
    add_burst(FaultKind::kDelay, c);
  }
  if (chance(0.2)) {
    FaultConfig c;
    c.duplicate_rate = logUniform(1e-3, 5e-2);
    add_burst(FaultKind::kDuplicates, c);
  }
  for (FaultKind kind :
       {FaultKind::kDisconnect, FaultKind::kRestart, FaultKind::kEmergencyStop, FaultKind::kStopRequest}) {
    if (chance(0.1)) {
      Fault fault;
      fault.kind = kind;
      fault.onset = fault.end = random_onset();
      faults.push_back(fault);
    }
  }

  const Duration hang_limit = at(planned_cycles * 3.0) + 30s;
  bool streaming = false;
  auto apply_line_faults = [&] {
    FaultConfig to_controller, to_host;
    for (const Fault& f : faults) {
      if (!f.started || f.ended || f.kind > FaultKind::kDuplicates) continue;
      for (auto [wanted, config] : {std::pair{f.to_controller, &to_controller}, std::pair{f.to_host, &to_host}}) {
        if (!wanted) continue;
        config->bit_error_rate = std::max(config->bit_error_rate, f.config.bit_error_rate);
        config->drop_rate = std::max(config->drop_rate, f.config.drop_rate);
        config->duplicate_rate = std::max(config->duplicate_rate, f.config.duplicate_rate);
        config->delay = std::max(config->delay, f.config.delay);
        config->jitter = std::max(config->jitter, f.config.jitter);
      }
    }
    cell.line.setFaults(to_controller, to_host);
  };
  cell.client.setIdle([&] {
    cell.simulator.poll();
    cell.clock.advance(kIdleStep);
    const Duration now = cell.clock.now() - t0;
    if (now > hang_limit) throw HangError("episode exceeded " + std::to_string(toSeconds(hang_limit)) + " s");
    if (!streaming) return;
    bool changed = false;
    for (Fault& f : faults) {
      if (!f.started && now >= f.onset) {
        f.started = true;
        f.started_at = now;
        switch (f.kind) {
          case FaultKind::kDisconnect:
            cell.line.disconnect();
            break;
          case FaultKind::kRestart:
            cell.simulator.restart();
            break;
          case FaultKind::kEmergencyStop:
            cell.client.envelope().emergencyStop("property test operator");
            break;
          case FaultKind::kStopRequest:
            cell.client.requestStop();
            break;
          default:
            changed = true;
        }
        if (f.kind > FaultKind::kDuplicates) {
          f.ended = true;
          f.ended_at = now;
        }
      }
      if (f.started && !f.ended && now >= f.end) {
        f.ended = true;
        f.ended_at = now;
        changed = true;
      }
    }
    if (changed) apply_line_faults();
  });

  ++stats.episodes;
  try {
    const Status connected = cell.client.connect();
    if (!connected) {
      ++stats.connect_failures;
      EXPECT_NE(stopCause(connected.message()), "") << "unclear connect error: " << connected.message();
      return;
    }
    streaming = true;
    const Result<StreamReport> report = cell.client.stream(*source);
    streaming = false;
    const Duration stream_end = cell.clock.now() - t0;
    // The line as it was at the end stays as it is while the controller is watched (a
    // burst still running keeps running): the stop must happen without help.
    std::string cause;
    if (report) {
      ++stats.completed;
    } else {
      ++stats.stopped;
      cause = stopCause(report.message());
      EXPECT_NE(cause, "") << "an unclear error: " << report.message();
      ++stats.stop_causes[cause.empty() ? "unclear" : cause];
    }

    // Safe stop: the controller leaves ALTER within a bounded time and then never moves.
    int controller_stop_cycles = 0;
    for (Duration waited{}; cell.simulator.state() == ControllerState::kAltering && waited < 3s; waited += kIdleStep) {
      cell.simulator.poll();
      cell.clock.advance(kIdleStep);
      controller_stop_cycles = static_cast<int>(waited / kPeriod);
    }
    EXPECT_NE(cell.simulator.state(), ControllerState::kAltering)
        << "the controller is still in ALTER 3 s after the host's stream ended (" << report.status().message() << ")";
    stats.worst_controller_stop_cycles = std::max(stats.worst_controller_stop_cycles, controller_stop_cycles);
    const Isometry3 rest = cell.simulator.pose();
    for (int i = 0; i < 200; ++i) {
      cell.simulator.poll();
      cell.clock.advance(kIdleStep);
    }
    EXPECT_TRUE(cell.simulator.pose().isApprox(rest, 0.0)) << "the robot moved after the stop";

    // Every executed cycle, as the simulator applied it.
    const std::vector<ExecutedSample>& executed = cell.simulator.executed();
    std::size_t run_start = 0;
    for (std::size_t i = 0; i < executed.size(); ++i) {
      const ExecutedSample& s = executed[i];
      if (s.cycle == 0) {
        run_start = i;
        continue;
      }
      ++stats.samples_checked;
      if (s.step > step_limit + checker.translationTolerance()) {
        violations.add("executed cycle " + std::to_string(s.cycle) + ": step " + std::to_string(s.step));
      }
      if (s.rotation_step > limits.max_rotation_step + checker.rotationTolerance()) {
        violations.add("executed cycle " + std::to_string(s.cycle) + ": rotation " + std::to_string(s.rotation_step));
      }
      const double outside = limits.workspace.exteriorDistance(s.world_from_flange.translation());
      if (outside > checker.translationTolerance()) {
        // A missed cycle under "hold last" repeats the last increment: the controller's own
        // extrapolation, not a correction the host sent (counted, reported).
        if (s.missed && session.missed.kind == MissedCycleKind::kHoldLast && session.mode.cumulative) {
          ++stats.extrapolated_outside_box;
        } else {
          violations.add("executed cycle " + std::to_string(s.cycle) + ": " + std::to_string(outside) +
                         " mm outside the box");
        }
      }
    }
    (void)run_start;

    // Every fault: resolved by the stop, or by corrections applied again after it ended.
    for (const Fault& f : faults) {
      if (!f.started || f.started_at > stream_end) continue;  // never injected
      ++stats.injected[name(f.kind)];
      const Duration end = f.ended ? f.ended_at : stream_end;
      std::optional<Duration> recovered_at;
      if (f.kind > FaultKind::kDuplicates) {
        // Events: a cut line, a restart and an e-stop must end the stream; a stop request
        // ends it cleanly (or something else stops it first).
        if (f.kind != FaultKind::kStopRequest) {
          EXPECT_FALSE(report) << name(f.kind) << " did not stop the stream";
        }
        if (report) recovered_at = stream_end;
      } else {
        if (report && !f.ended) recovered_at = stream_end;  // the run finished with the burst on
        for (const ExecutedSample& s : executed) {
          if (recovered_at) break;
          const Duration when = fromSeconds(s.time);
          if (s.cycle > 0 && !s.missed && when > end) recovered_at = when;
        }
        if (report && !recovered_at) recovered_at = stream_end;
      }
      Duration resolved_at{};
      if (recovered_at && *recovered_at <= stream_end) {
        ++stats.recovered[name(f.kind)];
        resolved_at = *recovered_at;
      } else {
        ++stats.stopped_by[name(f.kind)];
        resolved_at = stream_end;
      }
      const int cycles = static_cast<int>(std::max(Duration::zero(), resolved_at - end) / kPeriod);
      stats.worst_resolve_cycles = std::max(stats.worst_resolve_cycles, cycles);
      EXPECT_LE(cycles, kResolveCycles) << name(f.kind) << " resolved " << cycles << " cycles after it ended ("
                                        << (report ? std::string("completed") : report.message()) << ")";
    }

    // Clean recovery after a stop: the host reconnects and reads where the robot is.
    if (!report && !cell.line.isDisconnected()) {
      cell.line.setFaults({}, {});
      const Status again = cell.client.connect();
      EXPECT_TRUE(again) << "no reconnect after: " << report.message() << ": " << again.message();
      if (again) {
        auto status = cell.client.readStatus();
        EXPECT_TRUE(status) << status.message();
        if (status) {
          EXPECT_NE(status->state, ControllerState::kAltering);
          EXPECT_LT((status->world_from_flange.translation() - cell.simulator.pose().translation()).norm(), 1e-3);
          ++stats.reconnected;
        }
      }
    }
  } catch (const HangError& e) {
    ADD_FAILURE() << "hang: " << e.what();
  }
  stats.cycles += cell.simulator.counters().cycles;
  stats.corrections_checked += checker.checked();
  stats.largest_step_ratio = std::max(stats.largest_step_ratio, checker.largestStepRatio());
  stats.largest_rotation_ratio = std::max(stats.largest_rotation_ratio, checker.largestRotationRatio());
  stats.worst_episode_seconds = std::max(stats.worst_episode_seconds, toSeconds(cell.clock.now() - t0));
}

void print(const Stats& s, const Violations& v) {
  std::printf(
      "%llu cycles in %llu episodes: %llu completed, %llu stopped, %llu connect failures, %llu commands "
      "refused before the line\n",
      (unsigned long long)s.cycles, (unsigned long long)s.episodes, (unsigned long long)s.completed,
      (unsigned long long)s.stopped, (unsigned long long)s.connect_failures, (unsigned long long)s.refused_commands);
  std::printf(
      "%llu received corrections and %llu executed cycles checked; largest step %.3f and rotation %.3f of "
      "the limit; %llu violations\n",
      (unsigned long long)s.corrections_checked, (unsigned long long)s.samples_checked, s.largest_step_ratio,
      s.largest_rotation_ratio, (unsigned long long)v.count);
  for (const auto& [kind, n] : s.injected) {
    const auto count = [&](const std::map<std::string, std::uint64_t>& m) {
      auto it = m.find(kind);
      return it == m.end() ? 0ull : (unsigned long long)it->second;
    };
    std::printf("  fault %-24s injected %5llu: recovered %5llu, ended by a stop %5llu\n", kind.c_str(),
                (unsigned long long)n, count(s.recovered), count(s.stopped_by));
  }
  for (const auto& [cause, n] : s.stop_causes)
    std::printf("  stop: %-24s %llu\n", cause.c_str(), (unsigned long long)n);
  std::printf(
      "reconnected after %llu stops; worst: fault resolved %d cycles after it ended, controller out of "
      "ALTER %d cycles after the host stopped, episode %.1f s simulated; hold-last extrapolations "
      "outside the box: %llu\n",
      (unsigned long long)s.reconnected, s.worst_resolve_cycles, s.worst_controller_stop_cycles,
      s.worst_episode_seconds, (unsigned long long)s.extrapolated_outside_box);
  for (const std::string& line : v.first) std::printf("  violation: %s\n", line.c_str());
}

TEST(HostSafetyProperty, NoCorrectionOutsideTheEnvelopeAndEveryFaultEndsOver100000FaultyCycles) {
  Stats stats;
  Violations violations;
  std::uint64_t seed = 1;
  while (stats.cycles < 100000 && !HasFailure()) runEpisode(stats, violations, Weakening::kNone, seed++);
  print(stats, violations);
  EXPECT_EQ(violations.count, 0u);
  EXPECT_GE(stats.cycles, 100000u);
  // The run must exercise what it claims: faults of every kind, stops and recoveries, and
  // corrections near the limits.
  for (FaultKind kind : {FaultKind::kBitErrors, FaultKind::kDrops, FaultKind::kDelay, FaultKind::kDuplicates,
                         FaultKind::kDisconnect, FaultKind::kRestart, FaultKind::kEmergencyStop}) {
    EXPECT_GE(stats.injected[name(kind)], 30u) << name(kind);
  }
  EXPECT_GT(stats.stopped, 100u);
  EXPECT_GT(stats.completed, 100u);
  EXPECT_GT(stats.reconnected, 100u);
  EXPECT_GT(stats.largest_step_ratio, 0.95);
  EXPECT_GT(stats.largest_rotation_ratio, 0.95);
}

// Mutation check: the same episodes with the host's envelope weakened must be caught.
TEST(HostSafetyProperty, CheckerCatchesAWeakenedEnvelope) {
  for (Weakening weakening : {Weakening::kStep, Weakening::kSpeed, Weakening::kRotation, Weakening::kBox}) {
    Stats stats;
    Violations violations;
    std::uint64_t seed = 1;
    while (stats.cycles < 20000 && violations.count < 5) runEpisode(stats, violations, weakening, seed++);
    std::printf("weakening %d: %llu violations in %llu cycles, first: %s\n", static_cast<int>(weakening),
                (unsigned long long)violations.count, (unsigned long long)stats.cycles,
                violations.first.empty() ? "-" : violations.first.front().c_str());
    EXPECT_GE(violations.count, 5u) << "weakening " << static_cast<int>(weakening) << " went unnoticed";
  }
}

}  // namespace
}  // namespace seampilot::robot
