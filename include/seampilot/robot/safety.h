// The safety envelope: the only way to make a CheckedCorrection, the only thing the ALTER
// codec encodes as a correction. Checks per cycle:
//   - the predicted flange position stays inside the workspace box (world, mm);
//   - the step from the reported pose to the predicted one is within the per-cycle
//     translation and rotation limits and the speed limit (translation / cycle period);
//   - a watchdog: K consecutive cycles in which the host application supplied nothing
//     stop the motion;
//   - an emergency stop latch, callable from any thread.
// A violation latches the envelope stopped (with the reason) until reset(); the session
// then sends only hold() corrections and ends ALTER.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <mutex>
#include <string>

#include "seampilot/robot/alter.h"
#include "seampilot/robot/alter_protocol.h"
#include "seampilot/robot/clock.h"

namespace seampilot::robot {

struct SafetyLimits {
  // Flange positions allowed (world frame, mm); the default is a box around the 761's reach.
  Eigen::AlignedBox3d workspace{Eigen::Vector3d(-1400, -1400, -900), Eigen::Vector3d(1400, 1400, 1500)};
  double max_step = 8.0;                         // mm per cycle
  double max_rotation_step = 0.017453292519943;  // rad per cycle (1 deg)
  double max_speed = 250.0;                      // mm/s
  int watchdog_cycles = 3;                       // K

  [[nodiscard]] Status check() const;
  // The translation allowed in one cycle: min(max_step, max_speed * period).
  [[nodiscard]] double translationStepLimit(Duration cycle_period) const;
};

struct SafetyCounters {
  std::uint64_t checked = 0;
  std::uint64_t rejected = 0;
  std::uint64_t holds = 0;
  double largest_step = 0.0;           // mm, among accepted corrections
  double largest_rotation_step = 0.0;  // rad
};

class SafetyEnvelope {
 public:
  SafetyEnvelope(const SafetyLimits& limits, Duration cycle_period);

  // `current` is the commanded pose the controller reported for this cycle, `start` the
  // pose when ALTER began (for non-cumulative modes).
  Result<CheckedCorrection> check(std::uint32_t cycle, const Correction& correction, const AlterMode& mode,
                                  const Isometry3& current, const Isometry3& start);
  // The correction that keeps the robot where it is (always allowed, also when stopped).
  CheckedCorrection hold(std::uint32_t cycle, const AlterMode& mode, const Isometry3& current, const Isometry3& start);

  // Watchdog: call once per cycle.
  void suppliedByHost();
  void missedByHost();

  void emergencyStop(const std::string& reason);
  [[nodiscard]] bool isStopped() const;
  [[nodiscard]] bool isEmergencyStop() const;
  [[nodiscard]] std::string stopReason() const;
  void reset();

  [[nodiscard]] const SafetyLimits& limits() const { return limits_; }
  [[nodiscard]] Duration cyclePeriod() const { return cycle_period_; }
  [[nodiscard]] double translationStepLimit() const { return step_limit_; }
  [[nodiscard]] SafetyCounters counters() const;

 private:
  Status trip(const std::string& reason);

  SafetyLimits limits_;
  Duration cycle_period_;
  double step_limit_;
  mutable std::mutex mutex_;
  bool stopped_ = false;
  bool emergency_ = false;
  std::string reason_;
  int missed_ = 0;
  SafetyCounters counters_;
};

}  // namespace seampilot::robot
