#include "seampilot/robot/puma_kinematics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <set>

#include "test_support.h"

namespace seampilot::robot {
namespace {

constexpr double kPi = 3.14159265358979323846;

Joints randomJoints(const JointLimits& limits) {
  Joints q;
  for (int j = 0; j < 6; ++j) q[j] = test::uniform(std::max(limits.lower[j], -kPi), std::min(limits.upper[j], kPi));
  return q;
}

Joints degrees(double j1, double j2, double j3, double j4, double j5, double j6) {
  Joints q;
  q << j1, j2, j3, j4, j5, j6;
  return q * kPi / 180.0;
}

// Craig, "Introduction to Robotics", eq. (3.14): the PUMA 560's 0_T_6 in closed form.
Isometry3 craigPuma560(const Joints& q, const PumaGeometry& g) {
  const double c1 = std::cos(q[0]), s1 = std::sin(q[0]), c2 = std::cos(q[1]), s2 = std::sin(q[1]);
  const double c4 = std::cos(q[3]), s4 = std::sin(q[3]), c5 = std::cos(q[4]), s5 = std::sin(q[4]);
  const double c6 = std::cos(q[5]), s6 = std::sin(q[5]);
  const double c23 = std::cos(q[1] + q[2]), s23 = std::sin(q[1] + q[2]);
  Eigen::Matrix3d r;
  r(0, 0) = c1 * (c23 * (c4 * c5 * c6 - s4 * s6) - s23 * s5 * c6) + s1 * (s4 * c5 * c6 + c4 * s6);
  r(1, 0) = s1 * (c23 * (c4 * c5 * c6 - s4 * s6) - s23 * s5 * c6) - c1 * (s4 * c5 * c6 + c4 * s6);
  r(2, 0) = -s23 * (c4 * c5 * c6 - s4 * s6) - c23 * s5 * c6;
  r(0, 1) = c1 * (c23 * (-c4 * c5 * s6 - s4 * c6) + s23 * s5 * s6) + s1 * (c4 * c6 - s4 * c5 * s6);
  r(1, 1) = s1 * (c23 * (-c4 * c5 * s6 - s4 * c6) + s23 * s5 * s6) - c1 * (c4 * c6 - s4 * c5 * s6);
  r(2, 1) = -s23 * (-c4 * c5 * s6 - s4 * c6) + c23 * s5 * s6;
  r(0, 2) = -c1 * (c23 * c4 * s5 + s23 * c5) - s1 * s4 * s5;
  r(1, 2) = -s1 * (c23 * c4 * s5 + s23 * c5) + c1 * s4 * s5;
  r(2, 2) = s23 * c4 * s5 - c23 * c5;
  const double reach = g.a2 * c2 + g.a3 * c23 - g.d4 * s23;
  const Eigen::Vector3d p(c1 * reach - g.d3 * s1, s1 * reach + g.d3 * c1, -g.a3 * s23 - g.a2 * s2 - g.d4 * c23);
  return makeIsometry(r, p);
}

TEST(PumaKinematics, GenericDhMatchesCraigsPuma560ClosedForm) {
  const PumaKinematics puma560(PumaGeometry::puma560(), JointLimits::unlimited());
  for (int trial = 0; trial < 1000; ++trial) {
    const Joints q = randomJoints(JointLimits::unlimited());
    EXPECT_MATRIX_NEAR(puma560.forward(q).matrix(), craigPuma560(q, PumaGeometry::puma560()).matrix(), 1e-9);
  }
  // All joints zero: (a2 + a3, d3, -d4), tool z pointing down.
  const Isometry3 zero = puma560.forward(Joints::Zero());
  EXPECT_MATRIX_NEAR(zero.translation(), Eigen::Vector3d(452.12, 149.09, -433.07), 1e-9);
  EXPECT_MATRIX_NEAR(zero.linear(), Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-12);
}

TEST(PumaKinematics, Puma760ZeroPoseAndFlangeOffset) {
  const PumaKinematics puma;
  const Isometry3 zero = puma.forward(Joints::Zero());
  EXPECT_MATRIX_NEAR(zero.translation(), Eigen::Vector3d(650, 190, -600 - 125), 1e-9);
  // Arm straight up (J2 = -90, J3 = -90 in DH): wrist at 650 + 600 mm above the shoulder.
  const Isometry3 up = puma.forward(degrees(0, -90, -90, 0, 0, 0));
  EXPECT_MATRIX_NEAR(up.translation(), Eigen::Vector3d(0, 190, 1250 + 125), 1e-9);
  PumaGeometry longer = PumaGeometry::puma760();
  longer.flange_offset = 200;
  EXPECT_NEAR(PumaKinematics(longer).forward(Joints::Zero()).translation().z(), -800, 1e-9);
}

TEST(PumaKinematics, RoundTripOverRandomJointsInEveryConfiguration) {
  const PumaKinematics puma;
  std::set<std::string> seen;
  int checked = 0;
  double worst_joint = 0, worst_pose = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    const Joints q = randomJoints(JointLimits::puma761());
    const SingularityMargins m = puma.margins(q);
    if (m.wrist < 1e-3 || m.elbow < 1e-3 || m.shoulder < 1.0) continue;  // labels are ambiguous there
    const ArmConfiguration configuration = puma.configurationOf(q);
    seen.insert(toString(configuration));
    const Isometry3 pose = puma.forward(q);
    auto back = puma.inverse(pose, configuration, q);
    ASSERT_TRUE(back) << back.message() << " for " << q.transpose();
    worst_joint = std::max(worst_joint, (*back - q).cwiseAbs().maxCoeff());
    worst_pose = std::max(worst_pose, (puma.forward(*back).matrix() - pose.matrix()).cwiseAbs().maxCoeff());
    ++checked;
  }
  EXPECT_GT(checked, 4500);
  EXPECT_EQ(seen.size(), 8u);
  EXPECT_LT(worst_joint, 1e-7);
  EXPECT_LT(worst_pose, 1e-8);
}

TEST(PumaKinematics, EightDistinctSolutionsReproduceThePose) {
  const PumaKinematics puma(PumaGeometry::puma760(), JointLimits::unlimited());
  for (const auto& geometry : {PumaGeometry::puma760(), PumaGeometry::puma560()}) {
    const PumaKinematics kinematics(geometry, JointLimits::unlimited());
    for (int trial = 0; trial < 1000; ++trial) {
      const Joints q = randomJoints(JointLimits::unlimited());
      const SingularityMargins m = kinematics.margins(q);
      if (m.wrist < 1e-3 || m.elbow < 1e-3 || m.shoulder < 1.0) continue;
      const Isometry3 pose = kinematics.forward(q);
      const auto solutions = kinematics.inverseAll(pose);
      ASSERT_EQ(solutions.size(), 8u);
      std::set<std::string> labels;
      for (const Joints& solution : solutions) {
        EXPECT_MATRIX_NEAR(kinematics.forward(solution).matrix(), pose.matrix(), 1e-8);
        labels.insert(toString(kinematics.configurationOf(solution)));
      }
      EXPECT_EQ(labels.size(), 8u);
      for (const auto& configuration : ArmConfiguration::all()) {
        auto solution = kinematics.inverse(pose, configuration);
        ASSERT_TRUE(solution) << solution.message();
        EXPECT_EQ(kinematics.configurationOf(*solution), configuration);
      }
    }
  }
}

TEST(PumaKinematics, WristSingularityKeepsTheReferenceTheta4) {
  const PumaKinematics puma;
  for (double theta5 : {0.0, kPi}) {
    // theta5 = 180 deg lies beyond J5's limits: check it without limits.
    const PumaKinematics puma_any(PumaGeometry::puma760(), JointLimits::unlimited());
    const PumaKinematics& kinematics = theta5 == 0.0 ? puma : puma_any;
    Joints singular = degrees(20, -60, -120, 35, 0, -50);
    singular[4] = theta5;
    EXPECT_NEAR(kinematics.margins(singular).wrist, 0.0, 1e-12);
    const Isometry3 pose = kinematics.forward(singular);
    Joints reference = singular;
    reference[3] = 0.3;
    auto solution = kinematics.inverse(pose, kinematics.configurationOf(singular), reference);
    ASSERT_TRUE(solution) << solution.message();
    EXPECT_NEAR((*solution)[3], 0.3, 1e-12);
    EXPECT_MATRIX_NEAR(kinematics.forward(*solution).matrix(), pose.matrix(), 1e-8);
  }
}

TEST(PumaKinematics, SingularityMarginsAndPathCheckReportTheIndex) {
  const PumaKinematics puma;
  const Joints good = degrees(10, -45, -135, 20, 50, 10);
  const Joints wrist = degrees(10, -45, -135, 20, 1, 10);
  const Joints elbow = degrees(10, -45, -88, 20, 50, 10);  // a3 = 0: cos(theta3) ~ 0 is stretched
  // Shoulder: the wrist centre 29 mm from the J1 axis (in the arm plane), same configuration.
  const Joints shoulder = degrees(10, -67, -135, 20, 50, 10);
  EXPECT_NEAR(puma.margins(elbow).elbow, 2.0 * kPi / 180.0, 1e-9);
  EXPECT_NEAR(puma.margins(wrist).wrist, 1.0 * kPi / 180.0, 1e-9);
  EXPECT_LT(puma.margins(shoulder).shoulder, 50.0);
  EXPECT_GT(puma.margins(good).wrist, 0.8);

  std::vector<Isometry3> poses = {puma.forward(good), puma.forward(wrist), puma.forward(good), puma.forward(elbow),
                                  puma.forward(shoulder)};
  Isometry3 far = puma.forward(good);
  far.translation() = Eigen::Vector3d(1500, 0, 200);
  poses.push_back(far);
  const auto issues = checkPath(puma, poses, puma.configurationOf(good), good);
  ASSERT_EQ(issues.size(), 4u);
  EXPECT_EQ(issues[0].index, 1u);
  EXPECT_EQ(issues[0].kind, PathIssue::Kind::kNearSingular);
  EXPECT_NE(issues[0].message.find("point 1: near the wrist singularity"), std::string::npos) << issues[0].message;
  EXPECT_EQ(issues[1].index, 3u);
  EXPECT_NE(issues[1].message.find("elbow"), std::string::npos) << issues[1].message;
  EXPECT_EQ(issues[2].index, 4u);
  EXPECT_NE(issues[2].message.find("shoulder"), std::string::npos) << issues[2].message;
  EXPECT_EQ(issues[3].index, 5u);
  EXPECT_EQ(issues[3].kind, PathIssue::Kind::kUnreachable);
  EXPECT_NE(issues[3].message.find("point 5: out of reach"), std::string::npos) << issues[3].message;
}

TEST(PumaKinematics, JointJumpsAreReportedWhenAsked) {
  const PumaKinematics puma;
  const Joints a = degrees(10, -45, -135, 20, 50, 10);
  const Joints b = degrees(40, -45, -135, 20, 50, 10);
  const std::vector<Isometry3> poses = {puma.forward(a), puma.forward(b)};
  PathCheckOptions options;
  options.max_joint_step = 10 * kPi / 180;
  std::vector<Joints> solutions;
  const auto issues = checkPath(puma, poses, puma.configurationOf(a), a, options, &solutions);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].kind, PathIssue::Kind::kJointJump);
  EXPECT_NE(issues[0].message.find("joint 1 jumps by 30"), std::string::npos) << issues[0].message;
  ASSERT_EQ(solutions.size(), 2u);
  EXPECT_MATRIX_NEAR(solutions[1], b, 1e-8);
  EXPECT_TRUE(checkPath(puma, poses, puma.configurationOf(a), a).empty());
}

TEST(PumaKinematics, UnreachableAndJointLimitErrors) {
  const PumaKinematics puma;
  Isometry3 pose = puma.forward(degrees(0, -45, -135, 0, 45, 0));
  pose.translation() = Eigen::Vector3d(0, 0, 2000);
  auto far = puma.inverse(pose, {});
  ASSERT_FALSE(far);
  EXPECT_NE(far.message().find("out of reach"), std::string::npos) << far.message();
  pose.translation() = Eigen::Vector3d(20, 30, 400);
  auto axis = puma.inverse(pose, {});
  ASSERT_FALSE(axis);
  EXPECT_NE(axis.message().find("shoulder offset d3"), std::string::npos) << axis.message();
  // J1 at 170 deg is beyond +-160.
  const PumaKinematics unlimited(PumaGeometry::puma760(), JointLimits::unlimited());
  const Joints beyond = degrees(170, -45, -135, 0, 45, 0);
  auto limited = puma.inverse(unlimited.forward(beyond), unlimited.configurationOf(beyond), beyond);
  ASSERT_FALSE(limited);
  EXPECT_NE(limited.message().find("joint 1 would be at 170"), std::string::npos) << limited.message();
  EXPECT_TRUE(unlimited.inverse(unlimited.forward(beyond), unlimited.configurationOf(beyond), beyond));
}

TEST(PumaKinematics, ConfigurationFileOverridesAndErrorsNameTheLine) {
  const auto path = test::tempDir() / "puma.conf";
  {
    std::ofstream out(path);
    out << "# test configuration\nflange_offset 150  # a longer flange\nlimit 1 -90 90\n\na2 650\n";
  }
  auto config = loadPumaConfig(path);
  ASSERT_TRUE(config) << config.message();
  EXPECT_EQ(config->geometry.flange_offset, 150);
  EXPECT_NEAR(config->limits.upper[0], kPi / 2, 1e-15);
  EXPECT_NEAR(config->limits.upper[1], JointLimits::puma761().upper[1], 0.0);

  auto expectError = [&](const std::string& text, const std::string& message) {
    {
      std::ofstream out(path);
      out << text;
    }
    auto bad = loadPumaConfig(path);
    ASSERT_FALSE(bad) << text;
    EXPECT_NE(bad.message().find(message), std::string::npos) << bad.message();
  };
  expectError("a2 650\nspeed 3\n", "puma.conf:2: unknown key 'speed'");
  expectError("limit 7 -1 1\n", "puma.conf:1: joint 7 is not 1..6");
  expectError("\nlimit 2 10 -10\n", "puma.conf:2: joint 2 lower limit 10 is not below -10");
  expectError("d4 six hundred\n", "puma.conf:1: expected 'd4 <number>'");
  expectError("a2 -5\n", "a2 must be positive");
  auto missing = loadPumaConfig(test::tempDir() / "none.conf");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("none.conf: cannot open"), std::string::npos);
}

TEST(PumaKinematics, NamesConventionsAndContracts) {
  for (const auto& configuration : ArmConfiguration::all()) {
    EXPECT_EQ(*parseArmConfiguration(toString(configuration)), configuration);
  }
  EXPECT_FALSE(parseArmConfiguration("left up"));
  EXPECT_FALSE(parseArmConfiguration("left up noflip extra"));
  const Joints q = degrees(1, 2, 3, 4, 5, 6);
  EXPECT_MATRIX_NEAR(valFromDh(dhFromVal(q)), q, 1e-15);
  EXPECT_NEAR(dhFromVal(Joints::Zero())[1], -kPi / 2, 1e-15);
  PumaGeometry bad;
  bad.a2 = 0;
  EXPECT_FALSE(bad.check());
  EXPECT_THROW(PumaKinematics{bad}, ContractError);
  JointLimits inverted = JointLimits::puma761();
  inverted.lower[2] = inverted.upper[2] + 1;
  EXPECT_NE(inverted.check().message().find("joint 3"), std::string::npos);
  EXPECT_TRUE(JointLimits::puma761().contains(Joints::Zero()));
  EXPECT_FALSE(JointLimits::puma761().contains(degrees(0, 0, 0, 0, 120, 0)));
}

}  // namespace
}  // namespace seampilot::robot
