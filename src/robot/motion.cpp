#include "seampilot/robot/motion.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/euler.h"

namespace seampilot::robot {

using detail::concat;

// ---- TrapezoidProfile ----

TrapezoidProfile::TrapezoidProfile(double distance, double max_speed, double acceleration)
    : distance_(distance), acceleration_(acceleration) {
  SP_CHECK(distance >= 0.0 && std::isfinite(distance), "profile distance ", distance);
  SP_CHECK(max_speed > 0.0 && acceleration > 0.0, "profile speed ", max_speed, " acceleration ", acceleration);
  const double ramp_distance = max_speed * max_speed / (2.0 * acceleration);
  if (2.0 * ramp_distance >= distance) {
    peak_ = std::sqrt(distance * acceleration);
    ramp_time_ = peak_ / acceleration;
    cruise_time_ = 0.0;
  } else {
    peak_ = max_speed;
    ramp_time_ = max_speed / acceleration;
    cruise_time_ = (distance - 2.0 * ramp_distance) / max_speed;
  }
  duration_ = 2.0 * ramp_time_ + cruise_time_;
}

double TrapezoidProfile::position(double t) const {
  if (t <= 0.0) return 0.0;
  if (t >= duration_) return distance_;
  if (t < ramp_time_) return 0.5 * acceleration_ * t * t;
  const double ramp_distance = 0.5 * acceleration_ * ramp_time_ * ramp_time_;
  if (t < ramp_time_ + cruise_time_) return ramp_distance + peak_ * (t - ramp_time_);
  const double left = duration_ - t;
  return distance_ - 0.5 * acceleration_ * left * left;
}

double TrapezoidProfile::speed(double t) const {
  if (t <= 0.0 || t >= duration_) return 0.0;
  if (t < ramp_time_) return acceleration_ * t;
  if (t < ramp_time_ + cruise_time_) return peak_;
  return acceleration_ * (duration_ - t);
}

// ---- PoseTrajectory ----

Status MotionLimits::check() const {
  if (!(max_speed > 0.0)) return Status::error(concat("max speed must be positive, got ", max_speed, " mm/s"));
  if (!(max_acceleration > 0.0)) {
    return Status::error(concat("max acceleration must be positive, got ", max_acceleration, " mm/s^2"));
  }
  if (!(max_rotation_speed > 0.0)) return Status::error("max rotation speed must be positive");
  if (!(corner_angle >= 0.0)) return Status::error("corner angle must be >= 0");
  return Status::ok();
}

namespace {

Isometry3 interpolate(const Isometry3& a, const Isometry3& b, double u) {
  Isometry3 result = Isometry3::Identity();
  result.translation() = a.translation() + u * (b.translation() - a.translation());
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  result.linear() = qa.slerp(u, qb).toRotationMatrix();
  return result;
}

}  // namespace

Result<PoseTrajectory> PoseTrajectory::create(std::vector<Isometry3> waypoints, const MotionLimits& limits) {
  if (waypoints.empty()) return Status::error("a trajectory needs at least one waypoint");
  if (Status valid = limits.check(); !valid) return valid;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (!isRotation(waypoints[i].linear(), 1e-6) || !waypoints[i].translation().allFinite()) {
      return Status::error(concat("waypoint ", i, " is not a rigid pose"));
    }
  }
  PoseTrajectory trajectory;
  trajectory.limits_ = limits;
  trajectory.waypoints_ = std::move(waypoints);
  const auto& w = trajectory.waypoints_;
  const std::size_t n = w.size();
  trajectory.segment_start_.assign(n, 0.0);
  std::vector<Eigen::Vector3d> direction(n, Eigen::Vector3d::Zero());
  for (std::size_t i = 1; i < n; ++i) {
    const Eigen::Vector3d delta = w[i].translation() - w[i - 1].translation();
    const double rotation = rotationDistance(w[i - 1].linear(), w[i].linear());
    const double length = std::max(delta.norm(), rotation * limits.max_speed / limits.max_rotation_speed);
    trajectory.segment_start_[i] = trajectory.segment_start_[i - 1] + length;
    if (delta.norm() > 1e-6) direction[i] = delta.normalized();
  }
  // Runs: split where the direction turns by more than the corner angle, or where a
  // translating segment meets a rotation-only one.
  std::vector<std::size_t> breaks = {0};
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector3d& before = direction[i];
    const Eigen::Vector3d& after = direction[i + 1];
    const bool before_moves = !before.isZero(), after_moves = !after.isZero();
    bool corner = before_moves != after_moves;
    if (before_moves && after_moves) corner = std::acos(std::clamp(before.dot(after), -1.0, 1.0)) > limits.corner_angle;
    if (corner) breaks.push_back(i);
  }
  breaks.push_back(n - 1);
  double time = 0.0;
  for (std::size_t r = 0; r + 1 < breaks.size(); ++r) {
    const double from = trajectory.segment_start_[breaks[r]];
    const double to = trajectory.segment_start_[breaks[r + 1]];
    trajectory.runs_.push_back({time, from, TrapezoidProfile(to - from, limits.max_speed, limits.max_acceleration)});
    time += trajectory.runs_.back().profile.duration();
  }
  if (trajectory.runs_.empty()) trajectory.runs_.push_back({0.0, 0.0, TrapezoidProfile(0.0, 1.0, 1.0)});
  trajectory.duration_ = time;
  return trajectory;
}

double PoseTrajectory::distanceAt(double t) const {
  auto run =
      std::upper_bound(runs_.begin(), runs_.end(), t, [](double value, const Run& r) { return value < r.start_time; });
  if (run != runs_.begin()) --run;
  return run->start_distance + run->profile.position(t - run->start_time);
}

double PoseTrajectory::speedAt(double t) const {
  auto run =
      std::upper_bound(runs_.begin(), runs_.end(), t, [](double value, const Run& r) { return value < r.start_time; });
  if (run != runs_.begin()) --run;
  return run->profile.speed(t - run->start_time);
}

Isometry3 PoseTrajectory::poseAtDistance(double s) const {
  if (waypoints_.size() == 1 || s <= 0.0) return waypoints_.front();
  if (s >= segment_start_.back()) return waypoints_.back();
  const auto upper = std::upper_bound(segment_start_.begin(), segment_start_.end(), s);
  const std::size_t i = static_cast<std::size_t>(upper - segment_start_.begin());  // segment (i-1, i)
  const double length = segment_start_[i] - segment_start_[i - 1];
  const double u = length > 0.0 ? (s - segment_start_[i - 1]) / length : 1.0;
  return interpolate(waypoints_[i - 1], waypoints_[i], u);
}

Isometry3 PoseTrajectory::at(double t) const {
  return poseAtDistance(distanceAt(t));
}

std::size_t PoseTrajectory::waypointAt(double t) const {
  if (waypoints_.size() == 1) return 0;
  const double s = distanceAt(t);
  const auto upper = std::upper_bound(segment_start_.begin(), segment_start_.end(), s);
  const auto index = static_cast<std::size_t>(upper - segment_start_.begin());
  return std::min(index == 0 ? 0 : index - 1, waypoints_.size() - 2);
}

std::vector<Isometry3> PoseTrajectory::sample(Duration period) const {
  SP_CHECK(period > Duration::zero(), "sample period");
  const double dt = toSeconds(period);
  std::vector<Isometry3> samples;
  const auto count = static_cast<std::size_t>(std::ceil(duration_ / dt - 1e-9));
  for (std::size_t k = 1; k <= count; ++k) samples.push_back(at(std::min(duration_, k * dt)));
  if (samples.empty()) samples.push_back(waypoints_.back());
  return samples;
}

// ---- TrajectoryStreamer ----

TrajectoryStreamer::TrajectoryStreamer(PoseTrajectory trajectory, Duration cycle_period, int settle_cycles)
    : trajectory_(std::move(trajectory)), period_(toSeconds(cycle_period)), settle_cycles_(settle_cycles) {
  SP_CHECK(period_ > 0.0, "cycle period");
  SP_CHECK_GE(settle_cycles, 0);
}

double TrajectoryStreamer::distanceAt(double t) const {
  if (!stop_time_) return trajectory_.distanceAt(t);
  const double a = trajectory_.limits().max_acceleration;
  const double tau = std::clamp(t - *stop_time_, 0.0, end_time_ - *stop_time_);
  return stop_distance_ + stop_speed_ * tau - 0.5 * a * tau * tau;
}

std::optional<Isometry3> TrajectoryStreamer::next(const Isometry3& current) {
  const double end = stop_time_ ? end_time_ : trajectory_.duration();
  const double now = static_cast<double>(cycle_) * period_;
  if (now >= end - 1e-12) {
    // The last target is out: wait for the flange to get there.
    const Isometry3 final_pose = trajectory_.poseAtDistance(distanceAt(end));
    const bool arrived = (current.translation() - final_pose.translation()).norm() < 1e-3 &&
                         rotationDistance(current.linear(), final_pose.linear()) < 1e-5;
    if (arrived || settled_for_++ >= settle_cycles_) finished_ = true;
    ++cycle_;
    return final_pose;
  }
  ++cycle_;
  return trajectory_.poseAtDistance(distanceAt(std::min(end, static_cast<double>(cycle_) * period_)));
}

void TrajectoryStreamer::requestStop() {
  if (stop_time_ || finished_) return;
  const double now = static_cast<double>(cycle_) * period_;
  if (now >= trajectory_.duration()) return;  // already at the end
  stop_distance_ = trajectory_.distanceAt(now);
  stop_speed_ = trajectory_.speedAt(now);
  stop_time_ = now;
  end_time_ = now + stop_speed_ / trajectory_.limits().max_acceleration;
}

double TrajectoryStreamer::progress() const {
  if (finished_) return 1.0;
  const double total = trajectory_.totalDistance();
  if (total <= 0.0) return 0.0;
  return std::clamp(distanceAt(static_cast<double>(cycle_) * period_) / total, 0.0, 1.0);
}

std::size_t TrajectoryStreamer::currentWaypoint() const {
  return trajectory_.waypointAt(std::min(trajectory_.duration(), static_cast<double>(cycle_) * period_));
}

// ---- jog and step limiting ----

Isometry3 jogTarget(const Isometry3& current, AlterFrame frame, const Correction& step) {
  return applyIncrement(frame, current, step);
}

Result<PoseTrajectory> jogTrajectory(const Isometry3& current, AlterFrame frame, const Correction& step,
                                     const MotionLimits& limits) {
  if (!step.translation.allFinite() || !step.rotation.allFinite()) return Status::error("jog step is not finite");
  return PoseTrajectory::create({current, jogTarget(current, frame, step)}, limits);
}

Isometry3 limitStep(const Isometry3& current, const Isometry3& target, double max_translation, double max_rotation) {
  const double translation = (target.translation() - current.translation()).norm();
  const double rotation = rotationDistance(current.linear(), target.linear());
  double u = 1.0;
  if (translation > max_translation) u = std::min(u, max_translation / translation);
  if (rotation > max_rotation) u = std::min(u, max_rotation / rotation);
  return u < 1.0 ? interpolate(current, target, u) : target;
}

// ---- V+ export ----

namespace {

bool validVplusName(const std::string& name) {
  if (name.empty() || name.size() > 15 || !std::isalpha(static_cast<unsigned char>(name[0]))) return false;
  return std::all_of(name.begin(), name.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_'; });
}

std::string fixed3(double value) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.3f", std::abs(value) < 5e-4 ? 0.0 : value);
  return text;
}

}  // namespace

Result<std::string> vplusProgram(std::span<const Isometry3> poses, const VplusExportOptions& options) {
  if (!validVplusName(options.program_name)) {
    return Status::error("V+ program name '" + options.program_name +
                         "' must be a letter then letters, digits, '.' or '_' (15 characters at most)");
  }
  if (!validVplusName(options.location_name)) {
    return Status::error("V+ location name '" + options.location_name + "' is not a valid V+ name");
  }
  if (options.speed_percent && !(*options.speed_percent > 0.0 && *options.speed_percent <= 100.0)) {
    return Status::error(concat("V+ SPEED ", *options.speed_percent, " is not in (0, 100]"));
  }
  if (poses.empty()) return Status::error("V+ export: the path has no points");
  std::ostringstream out;
  out << ".PROGRAM " << options.program_name << "()\n";
  out << "; Exported by SeamPilot: " << poses.size() << " flange locations (W_T_F), mm and degrees.\n";
  out << "; TRANS(x, y, z, yaw, pitch, roll) in the V+ convention R = Rz(yaw)*Ry(pitch)*Rz(roll) (Z-Y'-Z'').\n";
  out << "; VAL II O, A, T assumed to be the same angles: likely but UNCONFIRMED - check one location first.\n";
  if (options.speed_percent) out << "    SPEED " << fixed3(*options.speed_percent) << "\n";
  for (const Isometry3& pose : poses) {
    const VplusEuler angles = vplusEulerFromRotation(pose.linear());
    const Eigen::Vector3d& p = pose.translation();
    out << "    SET " << options.location_name << " = TRANS(" << fixed3(p.x()) << ", " << fixed3(p.y()) << ", "
        << fixed3(p.z()) << ", " << fixed3(radToDeg(angles.yaw)) << ", " << fixed3(radToDeg(angles.pitch)) << ", "
        << fixed3(radToDeg(angles.roll)) << ")\n";
    out << "    MOVES " << options.location_name << "\n";
  }
  out << ".END\n";
  return out.str();
}

Status writeVplusProgram(const std::filesystem::path& path, std::span<const Isometry3> poses,
                         const VplusExportOptions& options) {
  auto program = vplusProgram(poses, options);
  if (!program) return Status::error(path.string() + ": " + program.message());
  return writeTextFileAtomically(path, *program);
}

// ---- path files ----

Result<std::vector<Isometry3>> readPathFile(const std::filesystem::path& path, std::vector<int>* line_numbers) {
  std::ifstream in(path);
  if (!in) return Status::error(path.string() + ": cannot open the path file");
  std::vector<Isometry3> poses;
  if (line_numbers) line_numbers->clear();
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::vector<std::string> tokens;
    for (std::string token; fields >> token;) tokens.push_back(token);
    if (tokens.empty()) continue;
    const std::string where = concat(path.string(), ":", line_number, ": ");
    if (tokens.size() != 6) {
      return Status::error(where + concat("expected 6 numbers 'x y z yaw pitch roll' (mm, deg), got ", tokens.size()));
    }
    double values[6];
    for (int i = 0; i < 6; ++i) {
      std::size_t used = 0;
      try {
        values[i] = std::stod(tokens[i], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != tokens[i].size() || !std::isfinite(values[i])) {
        static const char* const kNames[] = {"x", "y", "z", "yaw", "pitch", "roll"};
        return Status::error(where + concat(kNames[i], " '", tokens[i], "' is not a number"));
      }
    }
    SeedEuler angles;
    angles.yaw = degToRad(values[3]);
    angles.pitch = degToRad(values[4]);
    angles.roll = degToRad(values[5]);
    poses.push_back(makeIsometry(rotationFromSeedEuler(angles), Eigen::Vector3d(values[0], values[1], values[2])));
    if (line_numbers) line_numbers->push_back(line_number);
  }
  if (poses.empty()) return Status::error(path.string() + ": the path file has no points");
  return poses;
}

Status writePathFile(const std::filesystem::path& path, std::span<const Isometry3> poses) {
  std::ostringstream out;
  out << "# x y z (mm) yaw pitch roll (deg), R = Rz(roll) Ry(pitch) Rx(yaw); flange poses W_T_F\n";
  char line[256];
  for (const Isometry3& pose : poses) {
    const SeedEuler angles = seedEulerFromRotation(pose.linear());
    const Eigen::Vector3d& p = pose.translation();
    std::snprintf(line, sizeof(line), "%.4f %.4f %.4f %.6f %.6f %.6f\n", p.x(), p.y(), p.z(), radToDeg(angles.yaw),
                  radToDeg(angles.pitch), radToDeg(angles.roll));
    out << line;
  }
  return writeTextFileAtomically(path, out.str());
}

}  // namespace seampilot::robot
