#include "seampilot/robot/safety.h"

#include <cmath>

namespace seampilot::robot {

using detail::concat;

namespace {
double deg(double rad) {
  return rad * 57.295779513082323;
}
}  // namespace

Status SafetyLimits::check() const {
  if (workspace.isEmpty()) return Status::error("safety: the workspace box is empty");
  if (!(max_step > 0.0)) return Status::error(concat("safety: max step must be positive, got ", max_step, " mm"));
  if (!(max_rotation_step > 0.0)) return Status::error("safety: max rotation step must be positive");
  if (!(max_speed > 0.0)) return Status::error(concat("safety: max speed must be positive, got ", max_speed, " mm/s"));
  if (watchdog_cycles < 1) return Status::error(concat("safety: watchdog cycles must be >= 1, got ", watchdog_cycles));
  return Status::ok();
}

double SafetyLimits::translationStepLimit(Duration cycle_period) const {
  return std::min(max_step, max_speed * toSeconds(cycle_period));
}

SafetyEnvelope::SafetyEnvelope(const SafetyLimits& limits, Duration cycle_period)
    : limits_(limits), cycle_period_(cycle_period), step_limit_(limits.translationStepLimit(cycle_period)) {
  SP_CHECK(limits.check().isOk(), limits.check().isOk() ? "" : limits.check().message());
  SP_CHECK(cycle_period > Duration::zero(), "cycle period must be positive");
}

Status SafetyEnvelope::trip(const std::string& reason) {
  ++counters_.rejected;
  if (!stopped_) {
    stopped_ = true;
    reason_ = reason;
  }
  return Status::error(reason);
}

Result<CheckedCorrection> SafetyEnvelope::check(std::uint32_t cycle, const Correction& correction,
                                                const AlterMode& mode, const Isometry3& current,
                                                const Isometry3& start) {
  std::lock_guard lock(mutex_);
  ++counters_.checked;
  if (stopped_) {
    ++counters_.rejected;
    return Status::error("safety envelope stopped: " + reason_);
  }
  if (!correction.translation.allFinite() || !correction.rotation.allFinite()) {
    return trip(concat("safety: cycle ", cycle, ": correction is not finite"));
  }
  const Isometry3 predicted = poseAfter(mode, correction, current, start);
  const double step = (predicted.translation() - current.translation()).norm();
  const double rotation_step = rotationDistance(predicted.linear(), current.linear());
  if (step > step_limit_) {
    return trip(concat("safety: cycle ", cycle, ": step of ", step, " mm exceeds ", step_limit_, " mm per cycle (",
                       limits_.max_step, " mm, ", limits_.max_speed, " mm/s at ", toSeconds(cycle_period_) * 1e3,
                       " ms)"));
  }
  if (rotation_step > limits_.max_rotation_step) {
    return trip(concat("safety: cycle ", cycle, ": rotation step of ", deg(rotation_step), " deg exceeds ",
                       deg(limits_.max_rotation_step), " deg per cycle"));
  }
  if (!limits_.workspace.contains(predicted.translation())) {
    const Eigen::Vector3d p = predicted.translation();
    return trip(concat("safety: cycle ", cycle, ": flange would leave the workspace box at (", p.x(), ", ", p.y(), ", ",
                       p.z(), ") mm"));
  }
  counters_.largest_step = std::max(counters_.largest_step, step);
  counters_.largest_rotation_step = std::max(counters_.largest_rotation_step, rotation_step);
  return CheckedCorrection(cycle, correction);
}

CheckedCorrection SafetyEnvelope::hold(std::uint32_t cycle, const AlterMode& mode, const Isometry3& current,
                                       const Isometry3& start) {
  std::lock_guard lock(mutex_);
  ++counters_.holds;
  if (mode.cumulative) return CheckedCorrection(cycle, Correction{});
  return CheckedCorrection(cycle, correctionToward(mode, current, current, start));
}

void SafetyEnvelope::suppliedByHost() {
  std::lock_guard lock(mutex_);
  missed_ = 0;
}

void SafetyEnvelope::missedByHost() {
  std::lock_guard lock(mutex_);
  if (++missed_ >= limits_.watchdog_cycles && !stopped_) {
    stopped_ = true;
    reason_ = concat("watchdog: the host supplied no correction for ", missed_, " consecutive cycles");
  }
}

void SafetyEnvelope::emergencyStop(const std::string& reason) {
  std::lock_guard lock(mutex_);
  emergency_ = true;
  stopped_ = true;
  reason_ = "emergency stop: " + reason;
}

bool SafetyEnvelope::isStopped() const {
  std::lock_guard lock(mutex_);
  return stopped_;
}

bool SafetyEnvelope::isEmergencyStop() const {
  std::lock_guard lock(mutex_);
  return emergency_;
}

std::string SafetyEnvelope::stopReason() const {
  std::lock_guard lock(mutex_);
  return reason_;
}

void SafetyEnvelope::reset() {
  std::lock_guard lock(mutex_);
  stopped_ = false;
  emergency_ = false;
  reason_.clear();
  missed_ = 0;
}

SafetyCounters SafetyEnvelope::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

}  // namespace seampilot::robot
