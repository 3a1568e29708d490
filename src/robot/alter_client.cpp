#include "seampilot/robot/alter_client.h"

namespace seampilot::robot {

using detail::concat;

SessionOptions::SessionOptions() : link(alterLinkOptions()) {}

Status SessionOptions::check() const {
  if (cycle_period < std::chrono::milliseconds(1) || cycle_period > std::chrono::seconds(1)) {
    return Status::error(concat("cycle period ", toSeconds(cycle_period) * 1e3, " ms is outside 1..1000 ms"));
  }
  if (Status m = missed.check(); !m) return m;
  if (Status s = safety.check(); !s) return s;
  if (Status l = link.check(); !l) return l;
  if (silent_cycles < 2) return Status::error("silent cycles must be >= 2");
  if (!(step_margin > 0.0 && step_margin <= 1.0)) return Status::error("step margin must be in (0, 1]");
  return Status::ok();
}

AlterClient::AlterClient(Transport& transport, const Clock& clock, const SessionOptions& options,
                         std::unique_ptr<AlterCodec> codec)
    : transport_(transport),
      clock_(clock),
      options_(options),
      codec_(std::move(codec)),
      link_(options.link),
      envelope_(options.safety, options.cycle_period) {
  SP_CHECK(options.check().isOk(), options.check().isOk() ? "" : options.check().message());
}

Status AlterClient::flushOutput() {
  const Bytes out = link_.takeOutput();
  if (out.empty()) return Status::ok();
  if (Status written = transport_.write(out, std::chrono::milliseconds(100)); !written) {
    line_error_ = "serial line lost: " + written.message();
    return Status::error(line_error_);
  }
  return Status::ok();
}

Status AlterClient::pump() {
  if (!line_error_.empty()) return Status::error(line_error_);
  // What is queued (a correction just sent) goes out before waiting on the line: the
  // controller is waiting for it, and the wait would add up to a millisecond to its latency.
  if (Status flushed = flushOutput(); !flushed) return flushed;
  // Without an idle hook, wait a little on the line for the next bytes.
  const bool may_block = !idle_ && clock_.isRealTime();
  std::uint8_t buffer[1024];
  for (int i = 0; i < 16; ++i) {
    const Duration wait = (i == 0 && may_block) ? Duration(std::chrono::microseconds(500)) : Duration::zero();
    auto got = transport_.read(buffer, wait);
    if (!got) {
      line_error_ = "serial line lost: " + got.message();
      return Status::error(line_error_);
    }
    if (*got == 0) break;
    link_.receive(std::span(buffer, *got), clock_.now());
  }
  link_.tick(clock_.now());
  while (auto payload = link_.takeMessage()) {
    auto message = codec_->decodeController(*payload);
    if (!message) {
      ++bad_messages_;
      continue;
    }
    inbox_.push_back(*message);
  }
  return flushOutput();
}

Status AlterClient::linkError() const {
  if (link_.peerRestarted()) {
    return Status::error("the controller restarted the link (" + link_.haltReason() +
                         "); ALTER has ended on its side and the robot is stopped; reconnect to continue");
  }
  return Status::error("DDCMP link halted: " + link_.haltReason());
}

Status AlterClient::waitFor(const std::function<bool()>& done, Duration timeout, const std::string& what) {
  const TimePoint deadline = clock_.now() + timeout;
  while (true) {
    if (Status pumped = pump(); !pumped) return pumped;
    if (done()) return Status::ok();
    if (link_.state() == ddcmp::LinkState::kHalted) return linkError();
    if (clock_.now() >= deadline) {
      return Status::error(concat("timed out after ", toSeconds(timeout) * 1e3, " ms waiting for ", what));
    }
    if (idle_) idle_();
  }
}

Status AlterClient::connect() {
  inbox_.clear();
  link_.start(clock_.now());
  const Status status = waitFor([this] { return link_.isRunning(); }, options_.connect_timeout,
                                "the controller to answer DDCMP start-up (STRT/STACK) on " + transport_.name());
  if (!status) return status;
  // The ACK that completes start-up must get out before the first message.
  return pump();
}

Status AlterClient::sendMessage(const HostMessage& message) {
  if (!link_.isRunning()) return linkError();
  if (Status sent = link_.send(codec_->encode(message), clock_.now()); !sent) return sent;
  return pump();
}

Result<StatusMessage> AlterClient::awaitStatus(const std::function<bool(const StatusMessage&)>& accept,
                                               const std::string& what) {
  std::optional<StatusMessage> found;
  const Status status = waitFor(
      [&] {
        while (!inbox_.empty()) {
          ControllerMessage message = inbox_.front();
          inbox_.pop_front();
          if (const auto* s = std::get_if<StatusMessage>(&message); s && accept(*s)) {
            found = *s;
            return true;
          }
        }
        return false;
      },
      options_.reply_timeout, what);
  if (!status) return status;
  return *found;
}

Result<StatusMessage> AlterClient::readStatus() {
  if (!link_.isRunning()) return Status::error("not connected: call connect() first");
  inbox_.clear();
  if (Status sent = sendMessage(PoseRequest{}); !sent) return sent;
  return awaitStatus([](const StatusMessage&) { return true; }, "the controller's STATUS (pose read-back)");
}

void AlterClient::bestEffortStop(StopReason reason) {
  if (!link_.isRunning() || !line_error_.empty()) return;
  if (!link_.send(codec_->encode(HostMessage(AlterStop{reason})), clock_.now())) return;
  // Wait briefly for the controller to confirm; the error being reported matters more.
  (void)awaitStatus([](const StatusMessage& s) { return s.state != ControllerState::kAltering; },
                    "ALTER_STOP confirmation");
}

Result<StreamReport> AlterClient::stream(MotionSource& source, const StreamCallbacks& callbacks) {
  if (!link_.isRunning()) return Status::error("not connected: call connect() first");
  if (envelope_.isStopped()) return Status::error("safety envelope stopped: " + envelope_.stopReason());
  stop_requested_ = false;
  inbox_.clear();
  AlterStart start;
  start.mode = options_.mode;
  start.cycle_period = options_.cycle_period;
  start.missed = options_.missed;
  if (Status sent = sendMessage(start); !sent) return sent;
  auto started = awaitStatus([](const StatusMessage&) { return true; }, "the controller to accept ALTER_START");
  if (!started) return started.status();
  if (started->state != ControllerState::kAltering) {
    return Status::error("the controller refused ALTER_START (state " + toString(started->state) + ", " +
                         toString(started->fault) +
                         (started->fault == FaultCode::kProtocol ? ": check the cycle period" : "") + ")");
  }
  const Isometry3 alter_start = started->world_from_flange;
  const AlterMode mode = options_.mode;
  const double step_limit = envelope_.translationStepLimit() * options_.step_margin;
  const double rotation_limit = options_.safety.max_rotation_step * options_.step_margin;
  StreamReport report;
  report.final_pose = alter_start;
  bool stop_forwarded = false;

  auto fail = [&](StopReason reason, const std::string& message) -> Result<StreamReport> {
    bestEffortStop(reason);
    return Status::error(message);
  };

  while (true) {
    std::optional<CycleMessage> cycle;
    std::optional<StatusMessage> status;
    const Status waited = waitFor(
        [&] {
          while (!inbox_.empty()) {
            ControllerMessage message = inbox_.front();
            inbox_.pop_front();
            if (auto* c = std::get_if<CycleMessage>(&message)) {
              cycle = *c;  // when several queued up, answer only the newest
            } else {
              status = std::get<StatusMessage>(message);
              return true;
            }
          }
          return cycle.has_value();
        },
        options_.cycle_period * options_.silent_cycles, "the next CYCLE from the controller");
    if (!waited) {
      if (link_.state() == ddcmp::LinkState::kHalted || !line_error_.empty()) return waited;
      return fail(StopReason::kAbort, "the controller went silent during ALTER: " + waited.message());
    }
    if (status) {
      report.controller_missed = status->missed_total;
      report.final_pose = status->world_from_flange;
      if (status->state == ControllerState::kFault) {
        return Status::error(concat("controller fault during ALTER at cycle ", status->cycle, ": ",
                                    toString(status->fault), " (", status->missed_total,
                                    " missed cycles); the robot has stopped"));
      }
      if (status->state == ControllerState::kIdle) {
        return Status::error(concat("the controller ended ALTER at cycle ", status->cycle, " without a fault"));
      }
      if (!cycle) continue;
    }
    const Isometry3& current = cycle->world_from_flange;
    report.final_pose = current;
    ++report.cycles;

    if (envelope_.isStopped()) {
      (void)sendMessage(envelope_.hold(cycle->cycle, mode, current, alter_start));
      ++report.holds;
      return fail(envelope_.isEmergencyStop() ? StopReason::kEmergencyStop : StopReason::kSafety,
                  envelope_.stopReason());
    }
    if (stop_requested_ && !stop_forwarded) {
      source.requestStop();
      stop_forwarded = true;
      report.stopped_early = true;
    }
    const std::optional<Isometry3> target = source.next(current);
    Result<CheckedCorrection> checked = Status::error("no target");
    if (!target) {
      envelope_.missedByHost();
      checked = envelope_.hold(cycle->cycle, mode, current, alter_start);
      ++report.holds;
    } else {
      envelope_.suppliedByHost();
      const Isometry3 limited = limitStep(current, *target, step_limit, rotation_limit);
      checked = envelope_.check(cycle->cycle, correctionToward(mode, limited, current, alter_start), mode, current,
                                alter_start);
    }
    if (!checked) {
      (void)sendMessage(envelope_.hold(cycle->cycle, mode, current, alter_start));
      return fail(StopReason::kSafety, checked.message());
    }
    if (Status sent = sendMessage(*checked); !sent)
      return fail(StopReason::kAbort, "sending a correction: " + sent.message());
    if (callbacks.on_cycle) callbacks.on_cycle(*cycle, source.progress());
    if (envelope_.isStopped()) continue;  // the watchdog tripped: the next cycle stops
    if (source.finished()) break;
  }

  // Done: end ALTER and collect the controller's final word.
  if (Status sent = sendMessage(AlterStop{StopReason::kDone}); !sent) return sent;
  auto stopped = awaitStatus([](const StatusMessage& s) { return s.state != ControllerState::kAltering; },
                             "the controller to confirm ALTER_STOP");
  if (!stopped) return stopped.status();
  report.controller_missed = stopped->missed_total;
  report.final_pose = stopped->world_from_flange;
  report.safety = envelope_.counters();
  report.link = link_.counters();
  if (stopped->state == ControllerState::kFault) {
    return Status::error("controller fault at the end of ALTER: " + toString(stopped->fault));
  }
  return report;
}

}  // namespace seampilot::robot
