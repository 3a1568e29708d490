// ProjectAlterCodec: the PROJECT-DEFINED ALTER payload of docs/alter-protocol.md.
#include "seampilot/robot/alter_protocol.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "seampilot/core/euler.h"

namespace seampilot::robot {

using detail::concat;

std::string toString(ControllerState state) {
  switch (state) {
    case ControllerState::kIdle:
      return "idle";
    case ControllerState::kAltering:
      return "altering";
    case ControllerState::kFault:
      return "fault";
  }
  return "?";
}

std::string toString(FaultCode code) {
  switch (code) {
    case FaultCode::kNone:
      return "no fault";
    case FaultCode::kMissedCycles:
      return "missed cycles (policy fault)";
    case FaultCode::kHostWatchdog:
      return "host watchdog (no corrections)";
    case FaultCode::kUnreachable:
      return "corrected pose unreachable";
    case FaultCode::kJointLimit:
      return "joint limit";
    case FaultCode::kStepLimit:
      return "controller step limit";
    case FaultCode::kProtocol:
      return "protocol error";
    case FaultCode::kEmergencyStop:
      return "emergency stop";
    case FaultCode::kLinkLost:
      return "link lost during ALTER";
  }
  return "fault code " + std::to_string(static_cast<int>(code));
}

namespace {

constexpr std::uint8_t kLun = 0x0A;
constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kPrefix = 3;  // LUN, type, version

enum MessageType : std::uint8_t {
  kPoseRequest = 0x01,
  kAlterStart = 0x02,
  kCorrection = 0x03,
  kAlterStop = 0x04,
  kStatus = 0x81,
  kCycle = 0x82,
};

constexpr double kCorrectionMm = 1e-4;   // 0.1 um
constexpr double kCorrectionDeg = 1e-6;  // micro-degrees
constexpr double kPoseMm = 1e-4;
constexpr double kPoseDeg = 1e-5;

constexpr double kPi = 3.14159265358979323846;
double degToRadLocal(double deg) {
  return deg * kPi / 180.0;
}
double radToDegLocal(double rad) {
  return rad * 180.0 / kPi;
}

class Writer {
 public:
  Writer(std::uint8_t type) { bytes_ = {kLun, type, kVersion}; }
  void u8(std::uint8_t value) { bytes_.push_back(value); }
  void u32(std::uint32_t value) {
    for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  void fixed(double value, double step, const char* field) {
    const double scaled = std::round(value / step);
    // Both ends of the int32 range: INT32_MIN decodes, so it must encode (fuzz finding).
    SP_CHECK(std::isfinite(scaled) && scaled >= std::numeric_limits<std::int32_t>::min() &&
                 scaled <= std::numeric_limits<std::int32_t>::max(),
             "ALTER field ", field, " = ", value, " does not fit the wire format");
    u32(static_cast<std::uint32_t>(static_cast<std::int32_t>(scaled)));
  }
  Bytes take() { return std::move(bytes_); }

 private:
  Bytes bytes_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::uint8_t u8() { return bytes_[at_++]; }
  std::uint32_t u32() {
    std::uint32_t value = 0;
    for (int i = 0; i < 4; ++i) value |= static_cast<std::uint32_t>(bytes_[at_++]) << (8 * i);
    return value;
  }
  double fixed(double step) { return static_cast<std::int32_t>(u32()) * step; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = kPrefix;
};

void writePose(Writer& writer, const Isometry3& pose) {
  const VplusEuler angles = vplusEulerFromRotation(pose.linear());
  writer.fixed(pose.translation().x(), kPoseMm, "x");
  writer.fixed(pose.translation().y(), kPoseMm, "y");
  writer.fixed(pose.translation().z(), kPoseMm, "z");
  writer.fixed(radToDegLocal(angles.yaw), kPoseDeg, "yaw");
  writer.fixed(radToDegLocal(angles.pitch), kPoseDeg, "pitch");
  writer.fixed(radToDegLocal(angles.roll), kPoseDeg, "roll");
}

Isometry3 readPose(Reader& reader) {
  Isometry3 pose = Isometry3::Identity();
  pose.translation().x() = reader.fixed(kPoseMm);
  pose.translation().y() = reader.fixed(kPoseMm);
  pose.translation().z() = reader.fixed(kPoseMm);
  VplusEuler angles;
  angles.yaw = degToRadLocal(reader.fixed(kPoseDeg));
  angles.pitch = degToRadLocal(reader.fixed(kPoseDeg));
  angles.roll = degToRadLocal(reader.fixed(kPoseDeg));
  pose.linear() = rotationFromVplusEuler(angles);
  return pose;
}

std::string typeName(std::uint8_t type) {
  switch (type) {
    case kPoseRequest:
      return "POSE_REQUEST";
    case kAlterStart:
      return "ALTER_START";
    case kCorrection:
      return "CORRECTION";
    case kAlterStop:
      return "ALTER_STOP";
    case kStatus:
      return "STATUS";
    case kCycle:
      return "CYCLE";
    default:
      return concat("type 0x", std::hex, static_cast<int>(type));
  }
}

// LUN, version, type and exact length; returns the type.
Result<std::uint8_t> checkPrefix(std::span<const std::uint8_t> bytes, bool from_host) {
  if (bytes.size() < kPrefix) return Status::error(concat("ALTER message of ", bytes.size(), " bytes is too short"));
  if (bytes[0] != kLun)
    return Status::error(
        concat("ALTER message for LUN ", static_cast<int>(bytes[0]), ", expected ", static_cast<int>(kLun)));
  if (bytes[2] != kVersion) {
    return Status::error(concat("ALTER message version ", static_cast<int>(bytes[2]), ", this codec reads version ",
                                static_cast<int>(kVersion)));
  }
  const std::uint8_t type = bytes[1];
  std::size_t expected = 0;
  if (from_host) {
    expected = type == kPoseRequest  ? 3
               : type == kAlterStart ? 11
               : type == kCorrection ? 31
               : type == kAlterStop  ? 4
                                     : 0;
  } else {
    expected = type == kStatus ? 61 : type == kCycle ? 32 : 0;
  }
  if (expected == 0) {
    return Status::error(concat("ALTER ", typeName(type), " is not a ", from_host ? "host" : "controller", " message"));
  }
  if (bytes.size() != expected) {
    return Status::error(concat("ALTER ", typeName(type), ": ", bytes.size(), " bytes, expected ", expected));
  }
  return type;
}

class ProjectAlterCodec final : public AlterCodec {
 public:
  [[nodiscard]] std::string name() const override { return "SeamPilot project-defined ALTER payload v1"; }

  [[nodiscard]] Bytes encode(const HostMessage& message) const override {
    return std::visit(
        [](const auto& m) -> Bytes {
          using T = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<T, PoseRequest>) {
            return Writer(kPoseRequest).take();
          } else if constexpr (std::is_same_v<T, AlterStart>) {
            Writer writer(kAlterStart);
            const auto period_us = std::chrono::duration_cast<std::chrono::microseconds>(m.cycle_period).count();
            SP_CHECK(period_us > 0 && period_us <= 0xFFFFFFFFll, "cycle period ", period_us, " us");
            SP_CHECK(m.missed.check().isOk(), "missed-cycle policy");
            writer.u8(static_cast<std::uint8_t>(m.mode.frame));
            writer.u8(m.mode.cumulative ? 1 : 0);
            writer.u32(static_cast<std::uint32_t>(period_us));
            writer.u8(static_cast<std::uint8_t>(m.missed.kind));
            writer.u8(static_cast<std::uint8_t>(m.missed.fault_after));
            return writer.take();
          } else if constexpr (std::is_same_v<T, CheckedCorrection>) {
            Writer writer(kCorrection);
            writer.u32(m.cycle());
            const Correction& c = m.correction();
            writer.fixed(c.translation.x(), kCorrectionMm, "dx");
            writer.fixed(c.translation.y(), kCorrectionMm, "dy");
            writer.fixed(c.translation.z(), kCorrectionMm, "dz");
            writer.fixed(radToDegLocal(c.rotation.x()), kCorrectionDeg, "rx");
            writer.fixed(radToDegLocal(c.rotation.y()), kCorrectionDeg, "ry");
            writer.fixed(radToDegLocal(c.rotation.z()), kCorrectionDeg, "rz");
            return writer.take();
          } else {
            Writer writer(kAlterStop);
            writer.u8(static_cast<std::uint8_t>(m.reason));
            return writer.take();
          }
        },
        message);
  }

  [[nodiscard]] Bytes encode(const ControllerMessage& message) const override {
    return std::visit(
        [](const auto& m) -> Bytes {
          using T = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<T, StatusMessage>) {
            Writer writer(kStatus);
            writer.u8(static_cast<std::uint8_t>(m.state));
            writer.u8(static_cast<std::uint8_t>(m.fault));
            writer.u32(m.cycle);
            writer.u32(m.missed_total);
            writePose(writer, m.world_from_flange);
            for (double joint : m.joints) writer.fixed(radToDegLocal(joint), kPoseDeg, "joint");
            return writer.take();
          } else {
            Writer writer(kCycle);
            writer.u32(m.cycle);
            writer.u8(m.consecutive_missed);
            writePose(writer, m.world_from_flange);
            return writer.take();
          }
        },
        message);
  }

  [[nodiscard]] Result<DecodedHostMessage> decodeHost(std::span<const std::uint8_t> bytes) const override {
    auto type = checkPrefix(bytes, true);
    if (!type) return type.status();
    Reader reader(bytes);
    switch (*type) {
      case kPoseRequest:
        return DecodedHostMessage(PoseRequest{});
      case kAlterStart: {
        AlterStart start;
        const std::uint8_t frame = reader.u8();
        const std::uint8_t cumulative = reader.u8();
        const std::uint32_t period_us = reader.u32();
        const std::uint8_t kind = reader.u8();
        const std::uint8_t fault_after = reader.u8();
        if (frame > 1)
          return Status::error(concat("ALTER_START: frame ", static_cast<int>(frame), " is not 0 (world) or 1 (tool)"));
        if (cumulative > 1) return Status::error(concat("ALTER_START: cumulative flag ", static_cast<int>(cumulative)));
        if (period_us < 1000 || period_us > 1000000) {
          return Status::error(concat("ALTER_START: cycle period ", period_us, " us is outside 1 ms .. 1 s"));
        }
        if (kind > 2) return Status::error(concat("ALTER_START: missed-cycle policy ", static_cast<int>(kind)));
        if (fault_after < 1) return Status::error("ALTER_START: missed-cycle fault count 0");
        start.mode = {static_cast<AlterFrame>(frame), cumulative == 1};
        start.cycle_period = std::chrono::microseconds(period_us);
        start.missed = {static_cast<MissedCycleKind>(kind), fault_after};
        return DecodedHostMessage(start);
      }
      case kCorrection: {
        ReceivedCorrection received;
        received.cycle = reader.u32();
        for (int i = 0; i < 3; ++i) received.correction.translation[i] = reader.fixed(kCorrectionMm);
        for (int i = 0; i < 3; ++i) received.correction.rotation[i] = degToRadLocal(reader.fixed(kCorrectionDeg));
        return DecodedHostMessage(received);
      }
      default: {
        const std::uint8_t reason = reader.u8();
        if (reason > 3) return Status::error(concat("ALTER_STOP: reason ", static_cast<int>(reason)));
        return DecodedHostMessage(AlterStop{static_cast<StopReason>(reason)});
      }
    }
  }

  [[nodiscard]] Result<ControllerMessage> decodeController(std::span<const std::uint8_t> bytes) const override {
    auto type = checkPrefix(bytes, false);
    if (!type) return type.status();
    Reader reader(bytes);
    if (*type == kStatus) {
      StatusMessage status;
      const std::uint8_t state = reader.u8();
      const std::uint8_t fault = reader.u8();
      if (state > 2) return Status::error(concat("STATUS: state ", static_cast<int>(state)));
      if (fault > 8) return Status::error(concat("STATUS: fault code ", static_cast<int>(fault)));
      status.state = static_cast<ControllerState>(state);
      status.fault = static_cast<FaultCode>(fault);
      status.cycle = reader.u32();
      status.missed_total = reader.u32();
      status.world_from_flange = readPose(reader);
      for (double& joint : status.joints) joint = degToRadLocal(reader.fixed(kPoseDeg));
      return ControllerMessage(status);
    }
    CycleMessage cycle;
    cycle.cycle = reader.u32();
    cycle.consecutive_missed = reader.u8();
    cycle.world_from_flange = readPose(reader);
    return ControllerMessage(cycle);
  }

  [[nodiscard]] double correctionTranslationStep() const override { return kCorrectionMm; }
  [[nodiscard]] double correctionRotationStep() const override { return degToRadLocal(kCorrectionDeg); }
  [[nodiscard]] double poseTranslationStep() const override { return kPoseMm; }
  [[nodiscard]] double poseRotationStep() const override { return degToRadLocal(kPoseDeg); }
};

}  // namespace

std::unique_ptr<AlterCodec> makeProjectAlterCodec() {
  return std::make_unique<ProjectAlterCodec>();
}

ddcmp::LinkOptions alterLinkOptions() {
  ddcmp::LinkOptions options;
  options.retransmit_timeout = std::chrono::milliseconds(20);
  return options;
}

}  // namespace seampilot::robot
