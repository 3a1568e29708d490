#include "seampilot/robot/puma_kinematics.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <sstream>

#include "config_lines.h"

namespace seampilot::robot {

using detail::concat;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2.0;
constexpr double kWristSingular = 1e-9;  // |sin theta5| below this: theta4 + theta6 only

double wrapAngle(double angle) {
  angle = std::remainder(angle, 2.0 * kPi);  // [-pi, pi]
  return angle <= -kPi ? angle + 2.0 * kPi : angle;
}

double deg(double rad) {
  return rad * 180.0 / kPi;
}

}  // namespace

Isometry3 modifiedDhTransform(const DhRow& row, double theta) {
  Isometry3 transform = Isometry3::Identity();
  transform.rotate(Eigen::AngleAxisd(row.alpha, Eigen::Vector3d::UnitX()));
  transform.translate(Eigen::Vector3d(row.a, 0, 0));
  transform.rotate(Eigen::AngleAxisd(theta + row.theta_offset, Eigen::Vector3d::UnitZ()));
  transform.translate(Eigen::Vector3d(0, 0, row.d));
  return transform;
}

Isometry3 forwardKinematicsDh(std::span<const DhRow> rows, std::span<const double> joints) {
  SP_CHECK_EQ(rows.size(), joints.size(), "DH rows and joints");
  Isometry3 transform = Isometry3::Identity();
  for (std::size_t i = 0; i < rows.size(); ++i) transform = transform * modifiedDhTransform(rows[i], joints[i]);
  return transform;
}

PumaGeometry PumaGeometry::puma760() {
  return {};
}

PumaGeometry PumaGeometry::puma560() {
  return {431.8, 20.32, 149.09, 433.07, 0.0};
}

std::array<DhRow, 6> PumaGeometry::dhTable() const {
  return {{{0.0, 0.0, 0.0, 0.0},
           {-kHalfPi, 0.0, 0.0, 0.0},
           {0.0, a2, d3, 0.0},
           {-kHalfPi, a3, d4, 0.0},
           {kHalfPi, 0.0, 0.0, 0.0},
           {-kHalfPi, 0.0, 0.0, 0.0}}};
}

Status PumaGeometry::check() const {
  for (double value : {a2, a3, d3, d4, flange_offset}) {
    if (!std::isfinite(value)) return Status::error("PUMA geometry has a non-finite length");
  }
  if (a2 <= 0.0) return Status::error(concat("PUMA a2 must be positive, got ", a2, " mm"));
  if (std::hypot(a3, d4) <= 0.0) return Status::error("PUMA forearm length sqrt(a3^2 + d4^2) is zero");
  return Status::ok();
}

JointLimits JointLimits::puma761() {
  JointLimits limits;
  limits.lower << -160, -200, -225, -266, -100, -266;
  limits.upper << 160, 20, 45, 266, 100, 266;
  limits.lower *= kPi / 180.0;
  limits.upper *= kPi / 180.0;
  return limits;
}

JointLimits JointLimits::unlimited() {
  JointLimits limits;
  limits.lower.setConstant(-std::numeric_limits<double>::infinity());
  limits.upper.setConstant(std::numeric_limits<double>::infinity());
  return limits;
}

Status JointLimits::check() const {
  for (int i = 0; i < 6; ++i) {
    if (std::isnan(lower[i]) || std::isnan(upper[i]) || !(lower[i] < upper[i])) {
      return Status::error(
          concat("joint ", i + 1, " limits [", deg(lower[i]), ", ", deg(upper[i]), "] deg: lower must be below upper"));
    }
  }
  return Status::ok();
}

bool JointLimits::contains(const Joints& joints) const {
  return (joints.array() >= lower.array()).all() && (joints.array() <= upper.array()).all();
}

std::array<ArmConfiguration, 8> ArmConfiguration::all() {
  std::array<ArmConfiguration, 8> result;
  for (int i = 0; i < 8; ++i) {
    result[i] = {i & 1 ? Shoulder::kRight : Shoulder::kLeft, i & 2 ? Elbow::kDown : Elbow::kUp,
                 i & 4 ? Wrist::kFlip : Wrist::kNoFlip};
  }
  return result;
}

std::string toString(const ArmConfiguration& c) {
  return std::string(c.shoulder == ArmConfiguration::Shoulder::kLeft ? "left" : "right") +
         (c.elbow == ArmConfiguration::Elbow::kUp ? " up" : " down") +
         (c.wrist == ArmConfiguration::Wrist::kNoFlip ? " noflip" : " flip");
}

Result<ArmConfiguration> parseArmConfiguration(const std::string& text) {
  std::istringstream in(text);
  std::string shoulder, elbow, wrist, extra;
  in >> shoulder >> elbow >> wrist;
  const bool has_extra = static_cast<bool>(in >> extra);
  ArmConfiguration c;
  if ((shoulder != "left" && shoulder != "right") || (elbow != "up" && elbow != "down") ||
      (wrist != "noflip" && wrist != "flip") || has_extra) {
    return Status::error("arm configuration '" + text + "' is not '<left|right> <up|down> <noflip|flip>'");
  }
  c.shoulder = shoulder == "left" ? ArmConfiguration::Shoulder::kLeft : ArmConfiguration::Shoulder::kRight;
  c.elbow = elbow == "up" ? ArmConfiguration::Elbow::kUp : ArmConfiguration::Elbow::kDown;
  c.wrist = wrist == "noflip" ? ArmConfiguration::Wrist::kNoFlip : ArmConfiguration::Wrist::kFlip;
  return c;
}

Joints dhFromVal(const Joints& val) {
  Joints dh = val;
  dh[1] -= kHalfPi;
  dh[2] += kHalfPi;
  return dh;
}

Joints valFromDh(const Joints& dh) {
  Joints val = dh;
  val[1] += kHalfPi;
  val[2] -= kHalfPi;
  return val;
}

PumaKinematics::PumaKinematics(const PumaGeometry& geometry, const JointLimits& limits,
                               const Isometry3& world_from_base)
    : geometry_(geometry), limits_(limits), world_from_base_(world_from_base), table_(geometry.dhTable()) {
  SP_CHECK(geometry.check().isOk(), geometry.check().isOk() ? "" : geometry.check().message());
  SP_CHECK(limits.check().isOk(), limits.check().isOk() ? "" : limits.check().message());
}

Isometry3 PumaKinematics::forward(const Joints& joints) const {
  const Isometry3 base_from_link6 = forwardKinematicsDh(table_, std::span<const double>(joints.data(), 6));
  return world_from_base_ * base_from_link6 * Eigen::Translation3d(0, 0, geometry_.flange_offset);
}

ArmConfiguration PumaKinematics::configurationOf(const Joints& q) const {
  const auto& g = geometry_;
  const double c2 = std::cos(q[1]), s2 = std::sin(q[1]);
  const double c23 = std::cos(q[1] + q[2]), s23 = std::sin(q[1] + q[2]);
  // The arm plane: r horizontal from the J1 axis, z up; the shoulder at the origin.
  const double r_elbow = g.a2 * c2, z_elbow = -g.a2 * s2;
  const double r_wrist = g.a2 * c2 + g.a3 * c23 - g.d4 * s23;
  const double z_wrist = -g.a2 * s2 - g.a3 * s23 - g.d4 * c23;
  ArmConfiguration c;
  c.shoulder = r_wrist >= 0.0 ? ArmConfiguration::Shoulder::kLeft : ArmConfiguration::Shoulder::kRight;
  const double side = r_wrist >= 0.0 ? 1.0 : -1.0;
  c.elbow = side * (r_wrist * z_elbow - z_wrist * r_elbow) > 0.0 ? ArmConfiguration::Elbow::kUp
                                                                 : ArmConfiguration::Elbow::kDown;
  c.wrist = wrapAngle(q[4]) >= 0.0 ? ArmConfiguration::Wrist::kNoFlip : ArmConfiguration::Wrist::kFlip;
  return c;
}

SingularityMargins PumaKinematics::margins(const Joints& q) const {
  const auto& g = geometry_;
  SingularityMargins m;
  m.wrist = std::asin(std::min(1.0, std::abs(std::sin(q[4]))));
  const double forearm = std::hypot(g.a3, g.d4);
  m.elbow = std::asin(std::min(1.0, std::abs(g.a3 * std::sin(q[2]) + g.d4 * std::cos(q[2])) / forearm));
  const double s23 = std::sin(q[1] + q[2]), c23 = std::cos(q[1] + q[2]);
  m.shoulder = std::abs(g.a2 * std::cos(q[1]) + g.a3 * c23 - g.d4 * s23);
  return m;
}

Status PumaKinematics::reachable(const Eigen::Vector3d& p) const {
  const auto& g = geometry_;
  const double radial2 = p.x() * p.x() + p.y() * p.y();
  if (radial2 < g.d3 * g.d3) {
    return Status::error(concat("out of reach: the wrist centre is ", std::sqrt(radial2),
                                " mm from the J1 axis, closer than the shoulder offset d3 = ", g.d3, " mm"));
  }
  const double k = (p.squaredNorm() - g.a2 * g.a2 - g.a3 * g.a3 - g.d3 * g.d3 - g.d4 * g.d4) / (2.0 * g.a2);
  const double forearm2 = g.a3 * g.a3 + g.d4 * g.d4;
  if (k * k > forearm2) {
    const double in_plane = std::sqrt(std::max(0.0, p.squaredNorm() - g.d3 * g.d3));
    const double forearm = std::sqrt(forearm2);
    return Status::error(concat("out of reach: the wrist centre is ", in_plane,
                                " mm from the shoulder (in the arm plane), ", "the arm spans ",
                                std::abs(g.a2 - forearm), " .. ", g.a2 + forearm, " mm"));
  }
  return Status::ok();
}

std::vector<Joints> PumaKinematics::inverseAll(const Isometry3& world_from_flange, const Joints& reference) const {
  const auto& g = geometry_;
  const Isometry3 base_from_link6 =
      world_from_base_.inverse() * world_from_flange * Eigen::Translation3d(0, 0, -g.flange_offset);
  const Eigen::Vector3d p = base_from_link6.translation();
  const Eigen::Matrix3d r = base_from_link6.linear();
  std::vector<Joints> solutions;
  if (!reachable(p)) return solutions;
  const double px = p.x(), py = p.y(), pz = p.z();
  const double radial = std::sqrt(std::max(0.0, px * px + py * py - g.d3 * g.d3));
  const double k = (p.squaredNorm() - g.a2 * g.a2 - g.a3 * g.a3 - g.d3 * g.d3 - g.d4 * g.d4) / (2.0 * g.a2);
  const double elbow_root = std::sqrt(std::max(0.0, g.a3 * g.a3 + g.d4 * g.d4 - k * k));
  for (double shoulder_sign : {1.0, -1.0}) {
    const double theta1 = std::atan2(py, px) - std::atan2(g.d3, shoulder_sign * radial);  // Craig (4.58)
    const double c1 = std::cos(theta1), s1 = std::sin(theta1);
    const double r_in_plane = c1 * px + s1 * py;
    for (double elbow_sign : {1.0, -1.0}) {
      const double theta3 = std::atan2(g.a3, g.d4) - std::atan2(k, elbow_sign * elbow_root);  // (4.63)
      const double c3 = std::cos(theta3), s3 = std::sin(theta3);
      // r = A c23 + B s23, pz = B c23 - A s23.
      const double a = g.a2 * c3 + g.a3, b = g.a2 * s3 - g.d4;
      const double theta23 = std::atan2(b * r_in_plane - a * pz, a * r_in_plane + b * pz);
      const double theta2 = theta23 - theta3;
      Joints q;
      q << theta1, theta2, theta3, 0, 0, 0;
      const Isometry3 base_from_link3 =
          forwardKinematicsDh(std::span(table_.data(), 3), std::span<const double>(q.data(), 3));
      // link3_from_link6 rotation = Rx(-90) Rz(t4) Rx(90) Rz(t5) Rx(-90) Rz(t6):
      //   [c4c5c6-s4s6, -c4c5s6-s4c6, -c4s5; s5c6, -s5s6, c5; -s4c5c6-c4s6, s4c5s6-c4c6, s4s5]
      const Eigen::Matrix3d m = base_from_link3.linear().transpose() * r;
      const double c5 = std::clamp(m(1, 2), -1.0, 1.0);
      const double s5_abs = std::hypot(m(0, 2), m(2, 2));
      for (double wrist_sign : {1.0, -1.0}) {
        Joints solution = q;
        if (s5_abs < kWristSingular) {
          // J4 and J6 aligned: keep theta4 from the reference, the sum or difference goes to theta6.
          const double theta4 = reference[3];
          solution[3] = theta4;
          if (c5 > 0) {
            solution[4] = 0.0;
            solution[5] = std::atan2(-m(2, 0), m(0, 0)) - theta4;  // theta4 + theta6
          } else {
            solution[4] = kPi;
            solution[5] = theta4 - std::atan2(m(2, 0), -m(0, 0));  // theta4 - theta6
          }
          if (wrist_sign < 0) continue;  // one solution, not two, at the singularity
        } else {
          const double s5 = wrist_sign * s5_abs;
          solution[4] = std::atan2(s5, c5);
          solution[3] = std::atan2(m(2, 2) / s5, -m(0, 2) / s5);
          solution[5] = std::atan2(-m(1, 1) / s5, m(1, 0) / s5);
        }
        for (int j = 0; j < 6; ++j) solution[j] = wrapAngle(solution[j]);
        solutions.push_back(solution);
      }
    }
  }
  return solutions;
}

Result<Joints> PumaKinematics::inverse(const Isometry3& world_from_flange, const ArmConfiguration& configuration,
                                       const Joints& reference) const {
  const Isometry3 base_from_link6 =
      world_from_base_.inverse() * world_from_flange * Eigen::Translation3d(0, 0, -geometry_.flange_offset);
  if (Status reach = reachable(base_from_link6.translation()); !reach) return reach;
  const auto candidates = inverseAll(world_from_flange, reference);
  for (const Joints& candidate : candidates) {
    ArmConfiguration found = configurationOf(candidate);
    // At the wrist singularity the flip/noflip choice does not exist.
    if (std::abs(std::sin(candidate[4])) < kWristSingular) found.wrist = configuration.wrist;
    if (!(found == configuration)) continue;
    Joints chosen = candidate;
    for (int j = 0; j < 6; ++j) {
      // The 2*pi equivalent nearest the reference that lies within the limits.
      const double base = candidate[j] + 2.0 * kPi * std::round((reference[j] - candidate[j]) / (2.0 * kPi));
      double best = std::numeric_limits<double>::quiet_NaN();
      for (int turn : {0, -1, 1, -2, 2}) {
        const double value = base + 2.0 * kPi * turn;
        if (value < limits_.lower[j] || value > limits_.upper[j]) continue;
        if (std::isnan(best) || std::abs(value - reference[j]) < std::abs(best - reference[j])) best = value;
      }
      if (std::isnan(best)) {
        return Status::error(concat("joint ", j + 1, " would be at ", deg(candidate[j]), " deg, outside its limits [",
                                    deg(limits_.lower[j]), ", ", deg(limits_.upper[j]), "] deg (configuration ",
                                    toString(configuration), ")"));
      }
      chosen[j] = best;
    }
    return chosen;
  }
  return Status::error("no inverse kinematics solution in configuration " + toString(configuration) +
                       " (the pose is on a configuration boundary)");
}

Result<PumaConfig> loadPumaConfig(const std::filesystem::path& path) {
  PumaConfig config;
  const Status read = config_lines::forEachConfigLine(
      path, "the PUMA configuration",
      [&](const std::string& where, const std::string& key, std::istringstream& fields) -> Status {
        if (key == "limit") {
          int joint = 0;
          double lower = 0, upper = 0;
          std::string extra;
          if (!(fields >> joint >> lower >> upper) || (fields >> extra)) {
            return Status::error(where + "expected 'limit <joint 1..6> <lower deg> <upper deg>'");
          }
          if (joint < 1 || joint > 6) return Status::error(where + concat("joint ", joint, " is not 1..6"));
          if (!(lower < upper))
            return Status::error(where + concat("joint ", joint, " lower limit ", lower, " is not below ", upper));
          config.limits.lower[joint - 1] = lower * kPi / 180.0;
          config.limits.upper[joint - 1] = upper * kPi / 180.0;
          return Status::ok();
        }
        double value = 0;
        if (Status number = config_lines::readConfigNumber(where, key, fields, value); !number) return number;
        if (key == "a2") {
          config.geometry.a2 = value;
        } else if (key == "a3") {
          config.geometry.a3 = value;
        } else if (key == "d3") {
          config.geometry.d3 = value;
        } else if (key == "d4") {
          config.geometry.d4 = value;
        } else if (key == "flange_offset") {
          config.geometry.flange_offset = value;
        } else {
          return Status::error(where + "unknown key '" + key + "' (a2 a3 d3 d4 flange_offset limit)");
        }
        return Status::ok();
      });
  if (!read) return read;
  if (Status valid = config.geometry.check(); !valid) return Status::error(path.string() + ": " + valid.message());
  return config;
}

std::vector<PathIssue> checkPath(const PumaKinematics& kinematics, std::span<const Isometry3> poses,
                                 const ArmConfiguration& configuration, const Joints& start,
                                 const PathCheckOptions& options, std::vector<Joints>* solutions) {
  std::vector<PathIssue> issues;
  if (solutions) solutions->clear();
  Joints previous = start;
  bool have_previous = false;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    auto joints = kinematics.inverse(poses[i], configuration, previous);
    if (!joints) {
      const bool limit = joints.message().find("limits") != std::string::npos;
      issues.push_back({i, limit ? PathIssue::Kind::kJointLimit : PathIssue::Kind::kUnreachable,
                        concat("point ", i, ": ", joints.message())});
      have_previous = false;
      continue;
    }
    if (solutions) solutions->push_back(*joints);
    const SingularityMargins m = kinematics.margins(*joints);
    const auto& t = options.thresholds;
    if (m.wrist < t.wrist) {
      issues.push_back({i, PathIssue::Kind::kNearSingular,
                        concat("point ", i, ": near the wrist singularity (theta5 ", deg(m.wrist),
                               " deg from 0/180, limit ", deg(t.wrist), " deg)")});
    } else if (m.elbow < t.elbow) {
      issues.push_back({i, PathIssue::Kind::kNearSingular,
                        concat("point ", i, ": near the elbow singularity (arm ", deg(m.elbow),
                               " deg from stretched/folded, limit ", deg(t.elbow), " deg)")});
    } else if (m.shoulder < t.shoulder) {
      issues.push_back({i, PathIssue::Kind::kNearSingular,
                        concat("point ", i, ": near the shoulder singularity (wrist centre ", m.shoulder,
                               " mm from the J1 axis, limit ", t.shoulder, " mm)")});
    }
    if (options.max_joint_step > 0.0 && have_previous) {
      Eigen::Index worst = 0;
      const double step = (*joints - previous).cwiseAbs().maxCoeff(&worst);
      if (step > options.max_joint_step) {
        issues.push_back({i, PathIssue::Kind::kJointJump,
                          concat("point ", i, ": joint ", worst + 1, " jumps by ", deg(step), " deg (limit ",
                                 deg(options.max_joint_step), " deg)")});
      }
    }
    previous = *joints;
    have_previous = true;
  }
  return issues;
}

}  // namespace seampilot::robot
