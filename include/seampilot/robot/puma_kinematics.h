// PUMA 760-series (761/762) kinematics: modified DH (Craig) from
// ../shared/notes/puma-link.md, analytic inverse kinematics with all eight arm
// configurations, joint limits and singularity margins.
//
// Joint convention: SeamPilot joint angles are the DH angles of the table (Craig's zero:
// with all joints at 0 the upper arm is horizontal along base x and the forearm hangs
// straight down). VAL's joint zero differs; one driver converts with VAL = DH + 90 deg on
// J2 and DH - 90 deg on J3 (unverified): valFromDh / dhFromVal apply that offset, nothing
// else in SeamPilot does.
//
// Frames: world_from_base (identity by default) * base_from_link6 * Tz(flange offset)
// gives world_from_flange (W_T_F). Units mm and radians.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/transform.h"

namespace seampilot::robot {

using Joints = Eigen::Matrix<double, 6, 1>;

// One row of a modified-DH table: alpha(i-1), a(i-1), d(i) and a constant theta offset.
struct DhRow {
  double alpha = 0.0;  // rad
  double a = 0.0;      // mm
  double d = 0.0;      // mm
  double theta_offset = 0.0;
};

// Rx(alpha) Tx(a) Rz(theta + offset) Tz(d): link(i-1) from link(i).
Isometry3 modifiedDhTransform(const DhRow& row, double theta);
// base_from_link_n for any modified-DH chain (rows.size() == joints.size()).
Isometry3 forwardKinematicsDh(std::span<const DhRow> rows, std::span<const double> joints);

// The PUMA structure: alpha = 0, -90, 0, -90, 90, -90 deg; a2, a3 (a(i-1) of joints 3, 4);
// d3, d4; and the flange offset along z6 (d6 in the note).
struct PumaGeometry {
  double a2 = 650.0;
  double a3 = 0.0;
  double d3 = 190.0;
  double d4 = 600.0;
  double flange_offset = 125.0;

  static PumaGeometry puma760();
  // Craig's PUMA 560 (a2 431.8, a3 20.32, d3 149.09, d4 433.07 mm), frame 6 at the wrist centre.
  static PumaGeometry puma560();
  [[nodiscard]] std::array<DhRow, 6> dhTable() const;
  [[nodiscard]] Status check() const;
};

struct JointLimits {
  Joints lower;
  Joints upper;
  // One source's PUMA 761 limits (DH convention, deg): J1 +-160, J2 -200..20, J3 -225..45,
  // J4 +-266, J5 +-100, J6 +-266.
  static JointLimits puma761();
  static JointLimits unlimited();
  [[nodiscard]] Status check() const;
  [[nodiscard]] bool contains(const Joints& joints) const;
};

struct ArmConfiguration {
  // Shoulder: kLeft when the wrist centre lies on the positive side of the arm plane's
  // horizontal axis (r = a2 c2 + a3 c23 - d4 s23 >= 0): reaching forward with the d3
  // offset on the arm's left, like a human left arm. kRight reaches over the back.
  enum class Shoulder : std::uint8_t { kLeft, kRight };
  // Elbow: kUp when the elbow is above the line from the shoulder to the wrist centre.
  enum class Elbow : std::uint8_t { kUp, kDown };
  // Wrist: kNoFlip when theta5 >= 0 (in (-pi, pi]), kFlip otherwise.
  enum class Wrist : std::uint8_t { kNoFlip, kFlip };
  Shoulder shoulder = Shoulder::kLeft;
  Elbow elbow = Elbow::kUp;
  Wrist wrist = Wrist::kNoFlip;
  bool operator==(const ArmConfiguration&) const = default;

  static std::array<ArmConfiguration, 8> all();
};
std::string toString(const ArmConfiguration& configuration);  // e.g. "left up noflip"
Result<ArmConfiguration> parseArmConfiguration(const std::string& text);

struct SingularityMargins {
  double wrist = 0.0;     // rad: |theta5| away from 0 / pi (J4 and J6 aligned)
  double elbow = 0.0;     // rad: the arm away from fully stretched or folded
  double shoulder = 0.0;  // mm: wrist centre away from the J1 axis (in the arm plane)
};

struct SingularityThresholds {
  double wrist = 0.087266462599716474;  // 5 deg
  double elbow = 0.087266462599716474;  // 5 deg
  double shoulder = 50.0;               // mm
};

// Joint angles from VAL's convention and back (see the file comment; unverified offsets).
Joints dhFromVal(const Joints& val);
Joints valFromDh(const Joints& dh);

class PumaKinematics {
 public:
  explicit PumaKinematics(const PumaGeometry& geometry = PumaGeometry::puma760(),
                          const JointLimits& limits = JointLimits::puma761(),
                          const Isometry3& world_from_base = Isometry3::Identity());

  [[nodiscard]] Isometry3 forward(const Joints& joints) const;  // world_from_flange
  [[nodiscard]] ArmConfiguration configurationOf(const Joints& joints) const;
  [[nodiscard]] SingularityMargins margins(const Joints& joints) const;

  // Every analytic solution (up to 8, fewer when out of reach), joint limits ignored,
  // angles in (-pi, pi]. At a wrist singularity theta4 is taken from `reference`.
  [[nodiscard]] std::vector<Joints> inverseAll(const Isometry3& world_from_flange,
                                               const Joints& reference = Joints::Zero()) const;
  // The solution in `configuration` within the joint limits, each joint the 2*pi
  // equivalent nearest to `reference`. Errors say whether the pose is out of reach or
  // which joint is beyond which limit.
  [[nodiscard]] Result<Joints> inverse(const Isometry3& world_from_flange, const ArmConfiguration& configuration,
                                       const Joints& reference = Joints::Zero()) const;

  [[nodiscard]] const PumaGeometry& geometry() const { return geometry_; }
  [[nodiscard]] const JointLimits& limits() const { return limits_; }
  [[nodiscard]] const Isometry3& worldFromBase() const { return world_from_base_; }

 private:
  Status reachable(const Eigen::Vector3d& wrist_in_base) const;

  PumaGeometry geometry_;
  JointLimits limits_;
  Isometry3 world_from_base_;
  std::array<DhRow, 6> table_;
};

// A text configuration file (all optional; '#' comments):
//   a2 650 / a3 0 / d3 190 / d4 600 / flange_offset 125      (mm)
//   limit <joint 1..6> <lower deg> <upper deg>
// Errors name the file and line.
struct PumaConfig {
  PumaGeometry geometry = PumaGeometry::puma760();
  JointLimits limits = JointLimits::puma761();
};
Result<PumaConfig> loadPumaConfig(const std::filesystem::path& path);

struct PathIssue {
  enum class Kind { kUnreachable, kJointLimit, kNearSingular, kJointJump };
  std::size_t index = 0;  // into the checked poses
  Kind kind = Kind::kUnreachable;
  std::string message;
};

struct PathCheckOptions {
  SingularityThresholds thresholds;
  double max_joint_step = 0.0;  // rad between consecutive poses; 0 disables the check
};

// Checks every pose before anything is streamed: reach, limits, singularity margins, and
// (optionally) joint jumps, following the solution from `start` in `configuration`.
// Returns the issues (empty when all is well); `solutions` gets the joints when non-null.
std::vector<PathIssue> checkPath(const PumaKinematics& kinematics, std::span<const Isometry3> poses,
                                 const ArmConfiguration& configuration, const Joints& start,
                                 const PathCheckOptions& options = {}, std::vector<Joints>* solutions = nullptr);

}  // namespace seampilot::robot
