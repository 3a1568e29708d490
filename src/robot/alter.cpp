#include "seampilot/robot/alter.h"

#include <Eigen/Geometry>

namespace seampilot::robot {

using detail::concat;

std::string toString(const AlterMode& mode) {
  return std::string(mode.frame == AlterFrame::kWorld ? "world" : "tool") +
         (mode.cumulative ? " cumulative" : " non-cumulative");
}

Result<AlterMode> parseAlterMode(const std::string& frame, bool cumulative) {
  if (frame == "world") return AlterMode{AlterFrame::kWorld, cumulative};
  if (frame == "tool") return AlterMode{AlterFrame::kTool, cumulative};
  return Status::error("frame '" + frame + "' is not world or tool");
}

Isometry3 correctionTransform(const Correction& correction) {
  Isometry3 transform = Isometry3::Identity();
  const double angle = correction.rotation.norm();
  if (angle > 0.0) transform.linear() = Eigen::AngleAxisd(angle, correction.rotation / angle).toRotationMatrix();
  transform.translation() = correction.translation;
  return transform;
}

Correction correctionFromTransform(const Isometry3& transform) {
  Correction correction;
  const Eigen::AngleAxisd axis_angle(Eigen::Matrix3d(transform.linear()));
  correction.rotation = axis_angle.axis() * axis_angle.angle();
  correction.translation = transform.translation();
  return correction;
}

Isometry3 applyIncrement(AlterFrame frame, const Isometry3& pose, const Correction& correction) {
  const Isometry3 increment = correctionTransform(correction);
  if (frame == AlterFrame::kTool) return pose * increment;
  Isometry3 result = pose;
  result.linear() = increment.linear() * pose.linear();
  result.translation() = pose.translation() + correction.translation;
  return result;
}

Isometry3 applyOffset(AlterFrame frame, const Isometry3& start, const Correction& offset) {
  return applyIncrement(frame, start, offset);
}

Correction correctionToward(const AlterMode& mode, const Isometry3& target, const Isometry3& current,
                            const Isometry3& start) {
  const Isometry3& from = mode.cumulative ? current : start;
  if (mode.frame == AlterFrame::kTool) return correctionFromTransform(from.inverse() * target);
  Isometry3 world_step = Isometry3::Identity();
  world_step.linear() = target.linear() * from.linear().transpose();
  world_step.translation() = target.translation() - from.translation();
  return correctionFromTransform(world_step);
}

Isometry3 poseAfter(const AlterMode& mode, const Correction& correction, const Isometry3& current,
                    const Isometry3& start) {
  return applyIncrement(mode.frame, mode.cumulative ? current : start, correction);
}

Status MissedCyclePolicy::check() const {
  if (fault_after < 1 || fault_after > 255) {
    return Status::error(concat("missed-cycle fault count must be 1..255, got ", fault_after));
  }
  return Status::ok();
}

std::string toString(MissedCycleKind kind) {
  switch (kind) {
    case MissedCycleKind::kZeroIncrement:
      return "zero";
    case MissedCycleKind::kHoldLast:
      return "hold";
    case MissedCycleKind::kFaultAfterN:
      return "fault";
  }
  return "?";
}

Result<MissedCycleKind> parseMissedCycleKind(const std::string& text) {
  if (text == "zero") return MissedCycleKind::kZeroIncrement;
  if (text == "hold") return MissedCycleKind::kHoldLast;
  if (text == "fault") return MissedCycleKind::kFaultAfterN;
  return Status::error("missed-cycle policy '" + text + "' is not one of zero, hold, fault");
}

AlterIntegrator::AlterIntegrator(const AlterMode& mode, const MissedCyclePolicy& policy, const Isometry3& start)
    : mode_(mode), policy_(policy), start_(start), commanded_(start) {
  SP_CHECK(policy.check().isOk(), policy.check().isOk() ? "" : policy.check().message());
}

void AlterIntegrator::apply(const Correction& correction) {
  consecutive_misses_ = 0;
  const Isometry3 before = commanded_;
  commanded_ = poseAfter(mode_, correction, commanded_, start_);
  last_correction_ = correction;
  last_applied_ = correction;
  if (!mode_.cumulative) last_applied_ = correctionToward({mode_.frame, true}, commanded_, before, start_);
}

bool AlterIntegrator::miss() {
  ++consecutive_misses_;
  ++total_misses_;
  last_applied_ = Correction{};
  if (policy_.kind == MissedCycleKind::kFaultAfterN && consecutive_misses_ >= policy_.fault_after) return false;
  if (policy_.kind == MissedCycleKind::kHoldLast && mode_.cumulative) {
    commanded_ = applyIncrement(mode_.frame, commanded_, last_correction_);
    last_applied_ = last_correction_;
  }
  return true;
}

}  // namespace seampilot::robot
