// ALTER semantics: what one cycle's correction does to the commanded flange pose
// (../shared/notes/puma-link.md, "Real-time path modification semantics").
//
//   world frame: translation added in world axes, rotation pre-multiplied (about world
//                axes, through the flange origin);
//   tool frame:  the increment is post-multiplied (flange axes);
//   cumulative:  increments integrate;   non-cumulative: the latest correction replaces
//                the accumulated offset, i.e. it is the whole offset from the start pose.
//
// A correction's rotation is a rotation vector (axis * angle): the note says "small
// rotations rx, ry, rz" without an order; the rotation vector is the order-free reading
// (project-defined, docs/alter-protocol.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "seampilot/core/error.h"
#include "seampilot/core/transform.h"

namespace seampilot::robot {

enum class AlterFrame : std::uint8_t { kWorld = 0, kTool = 1 };

struct AlterMode {
  AlterFrame frame = AlterFrame::kWorld;
  bool cumulative = true;
  bool operator==(const AlterMode&) const = default;
};
std::string toString(const AlterMode& mode);  // "world cumulative", "tool non-cumulative", ...
Result<AlterMode> parseAlterMode(const std::string& frame, bool cumulative);

struct Correction {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // mm
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();     // rotation vector, radians
  [[nodiscard]] double translationNorm() const { return translation.norm(); }
  [[nodiscard]] double rotationAngle() const { return rotation.norm(); }
  [[nodiscard]] bool isZero() const { return translation.isZero(0.0) && rotation.isZero(0.0); }
};

// [exp(rotation), translation] as an isometry.
Isometry3 correctionTransform(const Correction& correction);
// Inverse of correctionTransform (rotation angle in [0, pi]).
Correction correctionFromTransform(const Isometry3& transform);

// The pose after applying `correction` to `pose` in `frame` (one cumulative step).
Isometry3 applyIncrement(AlterFrame frame, const Isometry3& pose, const Correction& correction);
// The pose that a non-cumulative correction (the whole offset) gives from `start`.
Isometry3 applyOffset(AlterFrame frame, const Isometry3& start, const Correction& offset);

// What the host must send so the commanded pose becomes `target`, given the mode, the
// pose now (cumulative) and the pose when ALTER started (non-cumulative).
Correction correctionToward(const AlterMode& mode, const Isometry3& target, const Isometry3& current,
                            const Isometry3& start);

// The pose a correction leads to (inverse of correctionToward).
Isometry3 poseAfter(const AlterMode& mode, const Correction& correction, const Isometry3& current,
                    const Isometry3& start);

// What the controller does in a cycle without a (timely) correction. The note leaves it
// to the application (DDCMP's own retransmission takes seconds).
enum class MissedCycleKind : std::uint8_t {
  kZeroIncrement = 0,  // no motion this cycle
  kHoldLast = 1,       // cumulative: repeat the last increment; non-cumulative: keep the offset
  kFaultAfterN = 2,    // no motion, and N consecutive misses fault (ALTER ends)
};
struct MissedCyclePolicy {
  MissedCycleKind kind = MissedCycleKind::kFaultAfterN;
  int fault_after = 3;  // consecutive misses that fault, for kFaultAfterN (1..255)
  [[nodiscard]] Status check() const;
  bool operator==(const MissedCyclePolicy&) const = default;
};
std::string toString(MissedCycleKind kind);  // zero, hold, fault
Result<MissedCycleKind> parseMissedCycleKind(const std::string& text);

// The controller's side of ALTER: integrates corrections cycle by cycle and applies the
// missed-cycle policy. Pure; the simulator adds kinematics on top.
class AlterIntegrator {
 public:
  AlterIntegrator(const AlterMode& mode, const MissedCyclePolicy& policy, const Isometry3& start);

  // One cycle with its correction.
  void apply(const Correction& correction);
  // One cycle without: returns false when the policy faults.
  bool miss();

  [[nodiscard]] const Isometry3& commanded() const { return commanded_; }
  [[nodiscard]] const Isometry3& start() const { return start_; }
  [[nodiscard]] const AlterMode& mode() const { return mode_; }
  [[nodiscard]] int consecutiveMisses() const { return consecutive_misses_; }
  [[nodiscard]] std::uint64_t totalMisses() const { return total_misses_; }
  // The increment actually applied in the last cycle (zero, the correction, or the held
  // one), as a cumulative increment in the mode's frame.
  [[nodiscard]] const Correction& lastApplied() const { return last_applied_; }

 private:
  AlterMode mode_;
  MissedCyclePolicy policy_;
  Isometry3 start_;
  Isometry3 commanded_;
  Correction last_correction_;
  Correction last_applied_;
  int consecutive_misses_ = 0;
  std::uint64_t total_misses_ = 0;
};

}  // namespace seampilot::robot
