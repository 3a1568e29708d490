#include "seampilot/robot/puma_simulator.h"

#include <cstdio>
#include <sstream>
#include <thread>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/euler.h"

namespace seampilot::robot {

using detail::concat;

Joints defaultHomeJoints() {
  Joints q;
  q << 0.0, -60.0, 15.0, 0.0, 45.0, 0.0;
  return q * (3.14159265358979323846 / 180.0);
}

Status SimulatorOptions::check() const {
  if (Status g = geometry.check(); !g) return g;
  if (Status l = limits.check(); !l) return l;
  if (!limits.contains(initial_joints)) return Status::error("simulator: the initial joints are outside the limits");
  if (cycle_period < std::chrono::milliseconds(1) || cycle_period > std::chrono::seconds(1)) {
    return Status::error(
        concat("simulator: cycle period ", toSeconds(cycle_period) * 1e3, " ms is outside 1..1000 ms"));
  }
  if (missed_override) {
    if (Status m = missed_override->check(); !m) return m;
  }
  if (tick_lead < Duration::zero() || tick_lead >= cycle_period) {
    return Status::error(concat("simulator: tick lead ", toSeconds(tick_lead) * 1e3,
                                " ms must be in [0, the cycle period ", toSeconds(cycle_period) * 1e3, " ms)"));
  }
  if (host_watchdog_cycles < 1) return Status::error("simulator: host watchdog cycles must be >= 1");
  if (!(max_step > 0 && max_rotation_step > 0 && max_joint_step > 0)) {
    return Status::error("simulator: step limits must be positive");
  }
  if (!(ignore_correction_rate >= 0.0 && ignore_correction_rate <= 1.0)) {
    return Status::error(concat("simulator: ignore-correction rate ", ignore_correction_rate, " is not in [0, 1]"));
  }
  return link.check();
}

PumaSimulator::PumaSimulator(Transport& transport, const Clock& clock, const SimulatorOptions& options,
                             std::unique_ptr<AlterCodec> codec)
    : transport_(transport),
      clock_(clock),
      options_(options),
      codec_(std::move(codec)),
      kinematics_(options.geometry, options.limits),
      link_(options.link),
      rng_(options.seed),
      started_at_(clock.now()),
      joints_(options.initial_joints) {
  SP_CHECK(options.check().isOk(), options.check().isOk() ? "" : options.check().message());
  configuration_ = kinematics_.configurationOf(joints_);
}

double PumaSimulator::secondsSinceStart(TimePoint now) const {
  return toSeconds(now - started_at_);
}

void PumaSimulator::poll() {
  const TimePoint now = clock_.now();
  if (!link_started_) {
    link_.start(now);
    link_started_ = true;
  }
  if (line_error_.empty()) {
    std::uint8_t buffer[1024];
    for (int i = 0; i < 16; ++i) {
      auto got = transport_.read(buffer, Duration::zero());
      if (!got) {
        line_error_ = got.message();
        if (state_ == ControllerState::kAltering) endAlter(FaultCode::kLinkLost);
        return;
      }
      if (*got == 0) break;
      link_.receive(std::span(buffer, *got), now);
    }
  } else {
    if (state_ == ControllerState::kAltering) endAlter(FaultCode::kLinkLost);
    return;
  }
  link_.tick(now);
  if (link_.state() == ddcmp::LinkState::kHalted) {
    // The host restarted the link or it gave up: ALTER cannot go on; start over.
    if (state_ == ControllerState::kAltering) endAlter(FaultCode::kLinkLost);
    ++counters_.link_restarts;
    link_.start(now);
  }
  while (auto payload = link_.takeMessage()) {
    auto message = codec_->decodeHost(*payload);
    if (!message) {
      ++counters_.bad_messages;
      continue;
    }
    handle(*message, now);
  }
  if (state_ == ControllerState::kAltering && now >= next_tick_) cycleTick(now);
  flush();
}

void PumaSimulator::run(const std::atomic<bool>& stop, TimePoint until) {
  while (!stop.load() && clock_.now() < until) {
    poll();
    if (!line_error_.empty()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    // Sleep on the line until bytes arrive or the next cycle is due (tick_lead before it: the
    // last stretch is waited out without sleeping, so the tick is on time).
    Duration wait = std::min<Duration>(std::chrono::milliseconds(5), std::max(Duration::zero(), until - clock_.now()));
    if (state_ == ControllerState::kAltering) {
      const Duration lead = clock_.isRealTime() ? options_.tick_lead : Duration::zero();
      wait = std::min(wait, std::max(Duration::zero(), next_tick_ - lead - clock_.now()));
    }
    if (auto timer = link_.nextTimer()) wait = std::min(wait, std::max(Duration::zero(), *timer - clock_.now()));
    std::uint8_t buffer[1024];
    auto got = transport_.read(buffer, wait);
    if (!got) {
      line_error_ = got.message();
      continue;
    }
    if (*got > 0) link_.receive(std::span(buffer, *got), clock_.now());
  }
}

void PumaSimulator::restart() {
  state_ = ControllerState::kIdle;
  fault_ = FaultCode::kNone;
  alter_.reset();
  pending_.reset();
  ++counters_.link_restarts;
  link_.start(clock_.now());
  link_started_ = true;
  flush();
}

void PumaSimulator::handle(const DecodedHostMessage& message, TimePoint now) {
  if (std::holds_alternative<PoseRequest>(message)) {
    sendStatus();
  } else if (const auto* start = std::get_if<AlterStart>(&message)) {
    const auto difference = start->cycle_period - options_.cycle_period;
    if (difference > std::chrono::microseconds(1) || difference < -std::chrono::microseconds(1)) {
      // The controller's trajectory cycle is fixed; refuse a host that expects another.
      const FaultCode previous = fault_;
      fault_ = FaultCode::kProtocol;
      sendStatus();
      fault_ = previous;
      return;
    }
    if (state_ == ControllerState::kAltering) {
      sendStatus();
      return;
    }
    startAlter(*start, now);
  } else if (const auto* correction = std::get_if<ReceivedCorrection>(&message)) {
    if (state_ != ControllerState::kAltering) return;
    if (correction->cycle == cycle_) {
      if (options_.ignore_correction_rate > 0.0 &&
          std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < options_.ignore_correction_rate) {
        return;
      }
      pending_ = *correction;
    } else if (correction->cycle < cycle_) {
      ++counters_.late_corrections;
    } else {
      ++counters_.bad_messages;
    }
  } else if (std::holds_alternative<AlterStop>(message)) {
    if (state_ == ControllerState::kAltering) {
      endAlter(FaultCode::kNone);
    } else {
      sendStatus();
    }
  }
}

void PumaSimulator::startAlter(const AlterStart& start, TimePoint now) {
  MissedCyclePolicy policy = options_.missed_override.value_or(start.missed);
  alter_.emplace(start.mode, policy, pose());
  configuration_ = kinematics_.configurationOf(joints_);
  state_ = ControllerState::kAltering;
  fault_ = FaultCode::kNone;
  cycle_ = 0;
  missed_this_run_ = 0;
  pending_.reset();
  ++counters_.alter_runs;
  executed_.push_back({secondsSinceStart(now), 0, pose(), joints_, 0.0, 0.0, false});
  sendStatus();
  sendCycle();
  next_tick_ = now + options_.cycle_period;
}

void PumaSimulator::endAlter(FaultCode fault) {
  state_ = fault == FaultCode::kNone ? ControllerState::kIdle : ControllerState::kFault;
  fault_ = fault;
  if (fault != FaultCode::kNone) ++counters_.faults;
  alter_.reset();
  pending_.reset();
  sendStatus();
  if (!options_.trajectory_log.empty()) (void)writeTrajectoryLog(options_.trajectory_log);
}

void PumaSimulator::cycleTick(TimePoint now) {
  const Isometry3 before = pose();
  bool missed = false;
  if (pending_ && pending_->cycle == cycle_) {
    const Correction correction = pending_->correction;
    pending_.reset();
    const Isometry3 predicted = poseAfter(alter_->mode(), correction, alter_->commanded(), alter_->start());
    if ((predicted.translation() - before.translation()).norm() > options_.max_step ||
        rotationDistance(predicted.linear(), before.linear()) > options_.max_rotation_step) {
      endAlter(FaultCode::kStepLimit);
      return;
    }
    alter_->apply(correction);
    ++counters_.corrections_applied;
  } else {
    missed = true;
    ++counters_.missed;
    ++missed_this_run_;
    if (!alter_->miss()) {
      endAlter(FaultCode::kMissedCycles);
      return;
    }
    if (alter_->consecutiveMisses() >= options_.host_watchdog_cycles) {
      endAlter(FaultCode::kHostWatchdog);
      return;
    }
  }
  auto joints = kinematics_.inverse(alter_->commanded(), configuration_, joints_);
  if (!joints) {
    endAlter(joints.message().find("limits") != std::string::npos ? FaultCode::kJointLimit : FaultCode::kUnreachable);
    return;
  }
  if ((*joints - joints_).cwiseAbs().maxCoeff() > options_.max_joint_step) {
    endAlter(FaultCode::kJointLimit);
    return;
  }
  joints_ = *joints;
  const Isometry3 after = pose();
  ++cycle_;
  ++counters_.cycles;
  executed_.push_back({secondsSinceStart(now), cycle_, after, joints_,
                       (after.translation() - before.translation()).norm(),
                       rotationDistance(before.linear(), after.linear()), missed});
  sendCycle();
  next_tick_ += options_.cycle_period;
  if (now > next_tick_) next_tick_ = now + options_.cycle_period;  // stalled: do not fire a burst
}

void PumaSimulator::sendStatus() {
  StatusMessage status;
  status.state = state_;
  status.fault = fault_;
  status.cycle = cycle_;
  status.missed_total = missed_this_run_;
  status.world_from_flange = pose();
  for (int j = 0; j < 6; ++j) status.joints[j] = joints_[j];
  send(codec_->encode(ControllerMessage(status)));
}

void PumaSimulator::sendCycle() {
  CycleMessage cycle;
  cycle.cycle = cycle_;
  cycle.consecutive_missed = static_cast<std::uint8_t>(std::min(255, alter_ ? alter_->consecutiveMisses() : 0));
  cycle.world_from_flange = pose();
  send(codec_->encode(ControllerMessage(cycle)));
}

void PumaSimulator::send(const Bytes& payload) {
  // A message that the link cannot take (not running, no buffer) is lost like on a real line.
  if (!link_.send(payload, clock_.now())) ++counters_.bad_messages;
}

void PumaSimulator::flush() {
  if (!line_error_.empty()) return;
  const Bytes bytes = link_.takeOutput();
  if (bytes.empty()) return;
  if (Status written = transport_.write(bytes, std::chrono::milliseconds(50)); !written) {
    line_error_ = written.message();
  }
}

Status PumaSimulator::writeTrajectoryLog(const std::filesystem::path& path) const {
  std::ostringstream out;
  out << "# SeamPilot PUMA 761 simulator: executed trajectory, one line per ALTER cycle\n"
      << "# time_s cycle x_mm y_mm z_mm yaw_deg pitch_deg roll_deg j1..j6_deg step_mm rotation_step_deg missed\n"
      << "# angles: seed 000 Euler, R = Rz(roll) Ry(pitch) Rx(yaw); joints in the DH convention\n";
  char line[512];
  for (const ExecutedSample& s : executed_) {
    const SeedEuler e = seedEulerFromRotation(s.world_from_flange.linear());
    const Eigen::Vector3d& p = s.world_from_flange.translation();
    std::snprintf(line, sizeof(line),
                  "%.6f %u %.4f %.4f %.4f %.5f %.5f %.5f %.5f %.5f %.5f %.5f %.5f %.5f %.5f %.6f %d\n", s.time, s.cycle,
                  p.x(), p.y(), p.z(), radToDeg(e.yaw), radToDeg(e.pitch), radToDeg(e.roll), radToDeg(s.joints[0]),
                  radToDeg(s.joints[1]), radToDeg(s.joints[2]), radToDeg(s.joints[3]), radToDeg(s.joints[4]),
                  radToDeg(s.joints[5]), s.step, radToDeg(s.rotation_step), s.missed ? 1 : 0);
    out << line;
  }
  return writeTextFileAtomically(path, out.str());
}

// ---- InProcessRobot ----

InProcessRobot::InProcessRobot(const SimulatorOptions& options, bool simulated_time,
                               const FaultConfig& host_to_controller, const FaultConfig& controller_to_host,
                               std::uint64_t seed, Duration step)
    : step_(step) {
  if (simulated_time) {
    auto manual = std::make_unique<ManualClock>();
    manual_ = manual.get();
    clock_ = std::move(manual);
  } else {
    clock_ = std::make_unique<SteadyClock>();
  }
  line_ = std::make_unique<MockSerialPair>(*clock_, seed, host_to_controller, controller_to_host);
  host_ = line_->takeA();
  controller_ = line_->takeB();
  simulator_ = std::make_unique<PumaSimulator>(*controller_, *clock_, options);
}

std::function<void()> InProcessRobot::idle() {
  return [this] {
    simulator_->poll();
    if (manual_) {
      manual_->advance(step_);
    } else {
      std::this_thread::sleep_for(step_);
    }
  };
}

void InProcessRobot::runFor(Duration duration) {
  const TimePoint end = clock_->now() + duration;
  auto step = idle();
  while (clock_->now() < end) step();
}

}  // namespace seampilot::robot
