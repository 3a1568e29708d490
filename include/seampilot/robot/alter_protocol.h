// The ALTER messages carried inside DDCMP data messages, behind one codec interface.
//
// PROJECT-DEFINED: the real VAL II ALTER payload and its LUN header are not public
// (../shared/notes/puma-link.md). docs/alter-protocol.md specifies the layout that
// ProjectAlterCodec implements; once a real controller trace exists, a second AlterCodec
// replaces it and nothing above this interface changes.
//
// Exchange: the controller is the clock. Every cycle it sends CYCLE k with the current
// flange pose; the host answers with the CORRECTION for cycle k before cycle k+1 starts,
// or the controller applies its missed-cycle policy.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <variant>

#include "seampilot/robot/alter.h"
#include "seampilot/robot/ddcmp_link.h"
#include "seampilot/robot/transport.h"

namespace seampilot::robot {

class SafetyEnvelope;

// A correction that passed the safety envelope. Only SafetyEnvelope constructs it, and the
// codec encodes only this type, so no correction reaches the line without the check.
class CheckedCorrection {
 public:
  [[nodiscard]] std::uint32_t cycle() const { return cycle_; }
  [[nodiscard]] const Correction& correction() const { return correction_; }

 private:
  friend class SafetyEnvelope;
  CheckedCorrection(std::uint32_t cycle, const Correction& correction) : cycle_(cycle), correction_(correction) {}
  std::uint32_t cycle_;
  Correction correction_;
};

// ---- host -> controller ----
struct PoseRequest {};
struct AlterStart {
  AlterMode mode;
  Duration cycle_period = std::chrono::milliseconds(28);
  MissedCyclePolicy missed;
};
enum class StopReason : std::uint8_t { kDone = 0, kAbort = 1, kEmergencyStop = 2, kSafety = 3 };
struct AlterStop {
  StopReason reason = StopReason::kDone;
};
using HostMessage = std::variant<PoseRequest, AlterStart, CheckedCorrection, AlterStop>;

// What the controller decodes from a CORRECTION.
struct ReceivedCorrection {
  std::uint32_t cycle = 0;
  Correction correction;
};
using DecodedHostMessage = std::variant<PoseRequest, AlterStart, ReceivedCorrection, AlterStop>;

// ---- controller -> host ----
enum class ControllerState : std::uint8_t { kIdle = 0, kAltering = 1, kFault = 2 };
enum class FaultCode : std::uint8_t {
  kNone = 0,
  kMissedCycles = 1,  // the missed-cycle policy faulted
  kHostWatchdog = 2,  // no correction for the controller's watchdog time
  kUnreachable = 3,   // the corrected pose has no inverse kinematics solution
  kJointLimit = 4,
  kStepLimit = 5,  // the controller's own per-cycle limit
  kProtocol = 6,   // a message the controller could not use
  kEmergencyStop = 7,
  kLinkLost = 8,  // the DDCMP link halted or the line died during ALTER
};
std::string toString(ControllerState state);
std::string toString(FaultCode code);

struct StatusMessage {
  ControllerState state = ControllerState::kIdle;
  FaultCode fault = FaultCode::kNone;
  std::uint32_t cycle = 0;         // last cycle sent
  std::uint32_t missed_total = 0;  // missed cycles since ALTER started
  Isometry3 world_from_flange = Isometry3::Identity();
  std::array<double, 6> joints{};  // radians, DH convention (puma_kinematics.h)
};
struct CycleMessage {
  std::uint32_t cycle = 0;
  std::uint8_t consecutive_missed = 0;
  Isometry3 world_from_flange = Isometry3::Identity();  // commanded pose at the start of the cycle
};
using ControllerMessage = std::variant<StatusMessage, CycleMessage>;

class AlterCodec {
 public:
  virtual ~AlterCodec() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual Bytes encode(const HostMessage& message) const = 0;
  [[nodiscard]] virtual Bytes encode(const ControllerMessage& message) const = 0;
  // Errors say which message and field is wrong.
  [[nodiscard]] virtual Result<DecodedHostMessage> decodeHost(std::span<const std::uint8_t> bytes) const = 0;
  [[nodiscard]] virtual Result<ControllerMessage> decodeController(std::span<const std::uint8_t> bytes) const = 0;
  // Wire resolution (for tolerances): a correction's translation (mm) and rotation (rad),
  // a pose's translation (mm) and angle (rad).
  [[nodiscard]] virtual double correctionTranslationStep() const = 0;
  [[nodiscard]] virtual double correctionRotationStep() const = 0;
  [[nodiscard]] virtual double poseTranslationStep() const = 0;
  [[nodiscard]] virtual double poseRotationStep() const = 0;
};

// The layout of docs/alter-protocol.md (version 1).
std::unique_ptr<AlterCodec> makeProjectAlterCodec();

// The DDCMP options SeamPilot uses on the ALTER link: V+'s 3 s retransmit timeout is
// about 100 cycles, so both ends use 20 ms, less than one cycle (project choice,
// docs/alter-protocol.md; raise it on slow lines, where a message takes longer than that).
ddcmp::LinkOptions alterLinkOptions();

}  // namespace seampilot::robot
