// Motion for the ALTER link: time-parameterised pose trajectories (trapezoidal speed
// profile with maximum speed and acceleration), their per-cycle streaming as targets, jog
// steps, a controlled stop, and the V+/VAL II program export for controllers driven
// offline.
//
// Streaming is closed-loop: each cycle the source gives the pose the flange should reach
// by the end of the cycle; the session turns (reported pose -> target) into a correction
// for the ALTER mode in use, limits the step to the envelope's, and passes it to the
// envelope. A missed cycle therefore delays the path but does not drift from it.
#pragma once

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/transform.h"
#include "seampilot/robot/alter.h"
#include "seampilot/robot/clock.h"

namespace seampilot::robot {

// Speed v(t) rising at `acceleration` to `max_speed`, cruising, falling to 0 over
// `distance` (a triangle when the distance is too short to reach max_speed).
class TrapezoidProfile {
 public:
  TrapezoidProfile(double distance, double max_speed, double acceleration);
  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] double distance() const { return distance_; }
  [[nodiscard]] double peakSpeed() const { return peak_; }
  [[nodiscard]] double position(double t) const;
  [[nodiscard]] double speed(double t) const;

 private:
  double distance_, acceleration_, peak_, ramp_time_, cruise_time_, duration_;
};

struct MotionLimits {
  double max_speed = 100.0;                   // mm/s along the path
  double max_acceleration = 500.0;            // mm/s^2
  double max_rotation_speed = 0.52359877559;  // rad/s (30 deg/s)
  double corner_angle = 0.26179938779914941;  // rad (15 deg): sharper corners are taken from standstill
  [[nodiscard]] Status check() const;
};

// A pose path through waypoints: positions linear and rotations slerped within each
// segment. A segment's length is max(translation, rotation * max_speed / max_rotation_speed),
// so neither speed is exceeded. Runs between sharp corners each get one trapezoid.
class PoseTrajectory {
 public:
  // Errors: fewer than one waypoint, bad limits, non-rigid poses.
  static Result<PoseTrajectory> create(std::vector<Isometry3> waypoints, const MotionLimits& limits);

  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] Isometry3 at(double t) const;
  // The index of the waypoint starting the segment in use at time t.
  [[nodiscard]] std::size_t waypointAt(double t) const;
  [[nodiscard]] const std::vector<Isometry3>& waypoints() const { return waypoints_; }
  // Path distance (s) at time t, speed along the path, and the pose at a path distance.
  [[nodiscard]] double distanceAt(double t) const;
  [[nodiscard]] double speedAt(double t) const;
  [[nodiscard]] Isometry3 poseAtDistance(double s) const;
  [[nodiscard]] double totalDistance() const { return segment_start_.empty() ? 0.0 : segment_start_.back(); }
  [[nodiscard]] const MotionLimits& limits() const { return limits_; }
  // One target per cycle: at(period), at(2 period), ..., ending with the last waypoint.
  [[nodiscard]] std::vector<Isometry3> sample(Duration period) const;

 private:
  struct Run {
    double start_time;
    double start_distance;
    TrapezoidProfile profile;
  };
  PoseTrajectory() = default;
  std::vector<Isometry3> waypoints_;
  std::vector<double> segment_start_;  // path distance at each waypoint
  std::vector<Run> runs_;
  MotionLimits limits_;
  double duration_ = 0.0;
};

// Where the flange should be at the end of a cycle; nullopt when the producer has nothing
// ready (the safety watchdog counts those).
class MotionSource {
 public:
  virtual ~MotionSource() = default;
  virtual std::optional<Isometry3> next(const Isometry3& current) = 0;
  [[nodiscard]] virtual bool finished() const = 0;
  // Decelerate (within the acceleration limit) and finish.
  virtual void requestStop() = 0;
  // 0..1 for progress displays.
  [[nodiscard]] virtual double progress() const = 0;
};

// Streams a PoseTrajectory cycle by cycle. After the last sample it keeps the final pose
// until the flange is there (within settle tolerances) or `settle_cycles` have passed.
class TrajectoryStreamer final : public MotionSource {
 public:
  TrajectoryStreamer(PoseTrajectory trajectory, Duration cycle_period, int settle_cycles = 40);
  std::optional<Isometry3> next(const Isometry3& current) override;
  [[nodiscard]] bool finished() const override { return finished_; }
  void requestStop() override;
  [[nodiscard]] double progress() const override;
  [[nodiscard]] const PoseTrajectory& trajectory() const { return trajectory_; }
  [[nodiscard]] bool stopRequested() const { return stop_time_.has_value(); }
  // The waypoint index of the segment being streamed.
  [[nodiscard]] std::size_t currentWaypoint() const;

 private:
  [[nodiscard]] double distanceAt(double t) const;
  PoseTrajectory trajectory_;
  double period_;
  int settle_cycles_;
  std::uint64_t cycle_ = 0;
  int settled_for_ = 0;
  bool finished_ = false;
  // Controlled stop: from (time, distance, speed) decelerate at max_acceleration.
  std::optional<double> stop_time_;
  double stop_distance_ = 0.0, stop_speed_ = 0.0, end_time_ = 0.0;
};

// A jog: the step applied to `current` in the world frame (translation added, rotation
// pre-multiplied) or the tool frame (post-multiplied), as one trajectory.
Isometry3 jogTarget(const Isometry3& current, AlterFrame frame, const Correction& step);
Result<PoseTrajectory> jogTrajectory(const Isometry3& current, AlterFrame frame, const Correction& step,
                                     const MotionLimits& limits);

// Moves `target` toward `current` so that the step is within both limits (mm, rad);
// used to catch up after missed cycles without exceeding the envelope.
Isometry3 limitStep(const Isometry3& current, const Isometry3& target, double max_translation, double max_rotation);

// ---- V+ / VAL II export ----
struct VplusExportOptions {
  std::string program_name = "seampilot.path";  // a letter, then letters, digits, '.', '_' (15 at most)
  std::string location_name = "p";
  std::optional<double> speed_percent;  // a SPEED instruction when set (0 < speed <= 100)
};

// `.PROGRAM name()`, one `SET p = TRANS(x, y, z, yaw, pitch, roll)` and `MOVES p` per pose
// (mm and degrees, V+ R = Rz(yaw) Ry(pitch) Rz(roll)), `.END`. The header comments say
// that VAL II's O, A, T being the same angles is likely but unconfirmed.
Result<std::string> vplusProgram(std::span<const Isometry3> world_from_flange, const VplusExportOptions& options);
Status writeVplusProgram(const std::filesystem::path& path, std::span<const Isometry3> world_from_flange,
                         const VplusExportOptions& options);

// ---- path files ----
// One point a line, "x y z yaw pitch roll" in mm and degrees, seed 000 Euler angles
// (R = Rz(roll) Ry(pitch) Rx(yaw)); '#' starts a comment; blank lines are skipped. The
// poses are flange poses W_T_F. Errors name the file and line.
// `line_numbers` (when given) gets each point's line in the file, for messages.
Result<std::vector<Isometry3>> readPathFile(const std::filesystem::path& path,
                                            std::vector<int>* line_numbers = nullptr);
Status writePathFile(const std::filesystem::path& path, std::span<const Isometry3> world_from_flange);

}  // namespace seampilot::robot
