// The host side of the ALTER link: DDCMP start-up, pose read-back, and streaming a
// MotionSource through the safety envelope, one correction per controller cycle.
//
// Every correction goes: source target -> limitStep (catch-up within the envelope's
// limits) -> correctionToward (the ALTER mode) -> SafetyEnvelope::check -> codec. Every
// failure (envelope, watchdog, e-stop, controller fault, link halt, line loss, controller
// silence, controller restart) ends the stream with a Status that says what happened,
// after sending ALTER_STOP when the line still works: the robot stops.
#pragma once

#include <atomic>
#include <deque>
#include <functional>
#include <memory>
#include <optional>

#include "seampilot/robot/alter_protocol.h"
#include "seampilot/robot/clock.h"
#include "seampilot/robot/ddcmp_link.h"
#include "seampilot/robot/motion.h"
#include "seampilot/robot/safety.h"

namespace seampilot::robot {

struct SessionOptions {
  Duration cycle_period = std::chrono::milliseconds(28);
  AlterMode mode;  // world cumulative
  MissedCyclePolicy missed;
  SafetyLimits safety;
  ddcmp::LinkOptions link;                             // alterLinkOptions() by default
  Duration connect_timeout = std::chrono::seconds(5);  // DDCMP start-up
  Duration reply_timeout = std::chrono::seconds(1);    // STATUS after a request
  int silent_cycles = 10;                              // no CYCLE for this many periods: controller gone
  double step_margin = 0.98;                           // catch-up steps use this share of the envelope limits

  SessionOptions();
  [[nodiscard]] Status check() const;
};

struct StreamReport {
  std::uint64_t cycles = 0;             // CYCLE messages answered
  std::uint32_t controller_missed = 0;  // missed cycles the controller counted
  std::uint64_t holds = 0;              // cycles answered with a hold
  Isometry3 final_pose = Isometry3::Identity();
  SafetyCounters safety;
  ddcmp::LinkCounters link;
  bool stopped_early = false;  // requestStop() was honoured
};

struct StreamCallbacks {
  // Called once per cycle with the reported pose and the source's progress (0..1).
  std::function<void(const CycleMessage&, double progress)> on_cycle;
};

class AlterClient {
 public:
  AlterClient(Transport& transport, const Clock& clock, const SessionOptions& options,
              std::unique_ptr<AlterCodec> codec = makeProjectAlterCodec());

  // When set, called whenever the client has nothing to do (the in-process simulator
  // pumps itself there); otherwise the client waits on the line.
  void setIdle(std::function<void()> idle) { idle_ = std::move(idle); }

  Status connect();
  [[nodiscard]] bool isConnected() const { return link_.isRunning(); }
  // POSE_REQUEST -> STATUS: W_T_F, joints, controller state.
  Result<StatusMessage> readStatus();
  // ALTER_START, one correction per CYCLE until the source finishes, ALTER_STOP.
  Result<StreamReport> stream(MotionSource& source, const StreamCallbacks& callbacks = {});

  // Thread-safe: a controlled stop (the source decelerates) of the running stream.
  void requestStop() { stop_requested_ = true; }
  // Thread-safe: e-stop latch (the stream ends at the next cycle with a hold + ALTER_STOP).
  SafetyEnvelope& envelope() { return envelope_; }
  [[nodiscard]] const ddcmp::Link& link() const { return link_; }
  [[nodiscard]] const SessionOptions& options() const { return options_; }
  [[nodiscard]] std::uint64_t badMessages() const { return bad_messages_; }

 private:
  // Moves bytes both ways, runs the link timers, decodes what arrived. Errors: line lost.
  Status pump();
  // Writes what the link has queued. Errors: line lost.
  Status flushOutput();
  // pump() until `done` or the timeout; the error says what was awaited.
  Status waitFor(const std::function<bool()>& done, Duration timeout, const std::string& what);
  Status linkError() const;
  Status sendMessage(const HostMessage& message);
  void bestEffortStop(StopReason reason);
  Result<StatusMessage> awaitStatus(const std::function<bool(const StatusMessage&)>& accept, const std::string& what);

  Transport& transport_;
  const Clock& clock_;
  SessionOptions options_;
  std::unique_ptr<AlterCodec> codec_;
  ddcmp::Link link_;
  SafetyEnvelope envelope_;
  std::function<void()> idle_;
  std::deque<ControllerMessage> inbox_;
  std::string line_error_;
  std::uint64_t bad_messages_ = 0;
  std::atomic<bool> stop_requested_{false};
};

}  // namespace seampilot::robot
