#include "seampilot/robot/motion.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <regex>

#include "seampilot/core/euler.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;

Isometry3 pose(double x, double y, double z, double rz_deg = 0) {
  return makeIsometry(Eigen::AngleAxisd(degToRad(rz_deg), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                          Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(),
                      Eigen::Vector3d(x, y, z));
}

TEST(Motion, TrapezoidMatchesTheClosedForm) {
  const TrapezoidProfile profile(100, 50, 100);
  EXPECT_NEAR(profile.duration(), 2.5, 1e-12);  // 0.5 s ramps, 1.5 s cruise
  EXPECT_NEAR(profile.position(0.5), 12.5, 1e-12);
  EXPECT_NEAR(profile.position(1.0), 37.5, 1e-12);
  EXPECT_NEAR(profile.position(2.5), 100, 1e-12);
  EXPECT_NEAR(profile.speed(1.0), 50, 1e-12);
  EXPECT_NEAR(profile.position(2.25), 100 - 0.5 * 100 * 0.0625, 1e-12);
  const TrapezoidProfile triangle(10, 100, 100);
  EXPECT_NEAR(triangle.peakSpeed(), std::sqrt(1000.0), 1e-12);
  EXPECT_NEAR(triangle.duration(), 2 * std::sqrt(1000.0) / 100, 1e-12);
  EXPECT_NEAR(triangle.position(triangle.duration() / 2), 5, 1e-12);
  EXPECT_EQ(TrapezoidProfile(0, 1, 1).duration(), 0.0);
  EXPECT_THROW(TrapezoidProfile(1, 0, 1), ContractError);
}

TEST(Motion, TrajectoryRespectsSpeedAccelerationAndRotationSpeed) {
  MotionLimits limits;
  limits.max_speed = 80;
  limits.max_acceleration = 400;
  limits.max_rotation_speed = degToRad(20);
  // A gently curving seam with a slow turn of the torch, then a 90 degree corner.
  std::vector<Isometry3> waypoints;
  for (int i = 0; i <= 20; ++i) waypoints.push_back(pose(600 + 5 * i, 100 + 0.05 * i * i, 200, i * 0.5));
  waypoints.push_back(pose(700, 100 + 20 + 50, 200, 10));
  auto trajectory = PoseTrajectory::create(waypoints, limits);
  ASSERT_TRUE(trajectory) << trajectory.message();
  const double dt = 1e-3;
  double previous_speed = 0;
  Isometry3 previous = trajectory->at(0);
  EXPECT_MATRIX_NEAR(previous.matrix(), waypoints.front().matrix(), 1e-12);
  for (double t = dt; t <= trajectory->duration() + 1e-9; t += dt) {
    const Isometry3 now = trajectory->at(t);
    const double speed = (now.translation() - previous.translation()).norm() / dt;
    const double rotation_speed = rotationDistance(previous.linear(), now.linear()) / dt;
    EXPECT_LE(speed, limits.max_speed * (1 + 1e-6)) << t;
    EXPECT_LE(rotation_speed, limits.max_rotation_speed * (1 + 1e-6)) << t;
    const double path_speed = trajectory->speedAt(t);
    EXPECT_LE(std::abs(path_speed - previous_speed), limits.max_acceleration * dt * (1 + 1e-6)) << t;
    previous_speed = path_speed;
    previous = now;
  }
  EXPECT_MATRIX_NEAR(trajectory->at(trajectory->duration()).matrix(), waypoints.back().matrix(), 1e-12);
  // The corner at waypoint 20 is taken from standstill.
  double corner_time = 0;
  for (double t = 0; t < trajectory->duration(); t += dt) {
    if (trajectory->waypointAt(t) == 20) {
      corner_time = t;
      break;
    }
  }
  EXPECT_LT(trajectory->speedAt(corner_time), limits.max_acceleration * 2 * dt);
}

TEST(Motion, SamplesEndOnTheLastWaypoint) {
  auto trajectory = PoseTrajectory::create({pose(600, 0, 200), pose(650, 0, 200)}, MotionLimits{});
  ASSERT_TRUE(trajectory);
  const auto samples = trajectory->sample(28ms);
  EXPECT_EQ(samples.size(), static_cast<std::size_t>(std::ceil(trajectory->duration() / 0.028)));
  EXPECT_MATRIX_NEAR(samples.back().matrix(), pose(650, 0, 200).matrix(), 1e-12);
  auto single = PoseTrajectory::create({pose(600, 0, 200)}, MotionLimits{});
  ASSERT_TRUE(single);
  EXPECT_EQ(single->duration(), 0.0);
  EXPECT_EQ(single->sample(28ms).size(), 1u);
}

TEST(Motion, TrajectoryErrors) {
  EXPECT_FALSE(PoseTrajectory::create({}, MotionLimits{}));
  MotionLimits bad;
  bad.max_acceleration = -1;
  auto limits = PoseTrajectory::create({pose(0, 0, 0)}, bad);
  ASSERT_FALSE(limits);
  EXPECT_NE(limits.message().find("max acceleration"), std::string::npos);
  Isometry3 sheared = pose(0, 0, 0);
  sheared.linear()(0, 1) = 0.5;
  auto rigid = PoseTrajectory::create({pose(0, 0, 0), sheared}, MotionLimits{});
  ASSERT_FALSE(rigid);
  EXPECT_NE(rigid.message().find("waypoint 1 is not a rigid pose"), std::string::npos);
}

TEST(Motion, StreamerFollowsTheSamplesAndFinishes) {
  auto trajectory = PoseTrajectory::create({pose(600, 0, 200), pose(660, 20, 180, 5)}, MotionLimits{});
  ASSERT_TRUE(trajectory);
  const auto samples = trajectory->sample(28ms);
  TrajectoryStreamer streamer(*trajectory, 28ms);
  Isometry3 current = pose(600, 0, 200);
  std::size_t k = 0;
  double last_progress = 0;
  while (!streamer.finished()) {
    auto target = streamer.next(current);
    ASSERT_TRUE(target);
    if (k < samples.size()) {
      EXPECT_MATRIX_NEAR(target->matrix(), samples[k].matrix(), 1e-12) << k;
    }
    EXPECT_GE(streamer.progress(), last_progress);
    last_progress = streamer.progress();
    current = *target;  // an ideal controller
    ASSERT_LT(++k, samples.size() + 5);
  }
  EXPECT_EQ(streamer.progress(), 1.0);
  EXPECT_MATRIX_NEAR(current.matrix(), pose(660, 20, 180, 5).matrix(), 1e-12);
}

TEST(Motion, StopDeceleratesWithinTheAccelerationLimit) {
  MotionLimits limits;
  limits.max_speed = 100;
  limits.max_acceleration = 500;
  auto trajectory = PoseTrajectory::create({pose(500, 0, 200), pose(800, 0, 200)}, limits);
  ASSERT_TRUE(trajectory);
  TrajectoryStreamer streamer(*trajectory, 28ms);
  Isometry3 current = pose(500, 0, 200);
  std::vector<double> x = {500};
  for (int k = 0; k < 40; ++k) {
    current = *streamer.next(current);
    x.push_back(current.translation().x());
  }
  streamer.requestStop();
  EXPECT_TRUE(streamer.stopRequested());
  while (!streamer.finished()) {
    current = *streamer.next(current);
    x.push_back(current.translation().x());
    ASSERT_LT(x.size(), 200u);
  }
  // At full speed (100 mm/s) a stop at 500 mm/s^2 takes 0.2 s and 10 mm.
  EXPECT_NEAR(current.translation().x(), x[40] + 10.0, 0.01);
  const double dt = 0.028;
  for (std::size_t i = 2; i < x.size(); ++i) {
    const double acceleration = ((x[i] - x[i - 1]) - (x[i - 1] - x[i - 2])) / (dt * dt);
    EXPECT_LE(std::abs(acceleration), limits.max_acceleration * 1.01) << i;
  }
  EXPECT_LT(current.translation().x(), 800);
}

TEST(Motion, LimitStepAndJogTargets) {
  const Isometry3 a = pose(600, 0, 200);
  const Isometry3 b = pose(620, 0, 200, 10);
  const Isometry3 limited = limitStep(a, b, 5.0, degToRad(1.0));
  EXPECT_NEAR((limited.translation() - a.translation()).norm(), 2.0, 1e-9);  // rotation binds: 1 of 10 deg
  EXPECT_NEAR(rotationDistance(a.linear(), limited.linear()), degToRad(1.0), 1e-9);
  EXPECT_MATRIX_NEAR(limitStep(a, b, 100, 1).matrix(), b.matrix(), 0.0);

  Correction step;
  step.translation = {0, 0, 10};
  // World: +z up. Tool: the flange z axis points down here, so the same step goes down.
  EXPECT_NEAR(jogTarget(a, AlterFrame::kWorld, step).translation().z(), 210, 1e-12);
  EXPECT_NEAR(jogTarget(a, AlterFrame::kTool, step).translation().z(), 190, 1e-12);
  auto jog = jogTrajectory(a, AlterFrame::kTool, step, MotionLimits{});
  ASSERT_TRUE(jog);
  EXPECT_NEAR(jog->at(jog->duration()).translation().z(), 190, 1e-12);
  step.translation.x() = std::nan("");
  EXPECT_FALSE(jogTrajectory(a, AlterFrame::kWorld, step, MotionLimits{}));
}

TEST(Motion, VplusProgramFormatAndConvention) {
  const Isometry3 down = pose(650, 190.25, -725.5);  // tool z pointing down: pitch 180
  VplusExportOptions options;
  options.program_name = "weld1";
  options.speed_percent = 20;
  auto program = vplusProgram(std::vector<Isometry3>{down}, options);
  ASSERT_TRUE(program) << program.message();
  EXPECT_EQ(program->rfind(".PROGRAM weld1()\n", 0), 0u);
  EXPECT_NE(program->find("R = Rz(yaw)*Ry(pitch)*Rz(roll)"), std::string::npos);
  EXPECT_NE(program->find("UNCONFIRMED"), std::string::npos);
  EXPECT_NE(program->find("    SPEED 20.000\n"), std::string::npos);
  EXPECT_NE(program->find("    SET p = TRANS(650.000, 190.250, -725.500, "), std::string::npos) << *program;
  EXPECT_NE(program->find("    MOVES p\n.END\n"), std::string::npos);

  // The TRANS angles rebuild the rotation within the 0.001 deg printed.
  std::vector<Isometry3> poses;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q(test::gaussian(1), test::gaussian(1), test::gaussian(1), test::gaussian(1));
    poses.push_back(makeIsometry(q.normalized().toRotationMatrix(),
                                 Eigen::Vector3d(test::uniform(-900, 900), test::uniform(-900, 900), 100)));
  }
  auto many = vplusProgram(poses, VplusExportOptions{});
  ASSERT_TRUE(many);
  const std::regex trans(R"(TRANS\(([-0-9.]+), ([-0-9.]+), ([-0-9.]+), ([-0-9.]+), ([-0-9.]+), ([-0-9.]+)\))");
  std::size_t index = 0;
  for (auto it = std::sregex_iterator(many->begin(), many->end(), trans); it != std::sregex_iterator(); ++it) {
    ASSERT_LT(index, poses.size());
    const auto& m = *it;
    const Eigen::Matrix3d r =
        rotationFromVplusEuler({degToRad(std::stod(m[4])), degToRad(std::stod(m[5])), degToRad(std::stod(m[6]))});
    EXPECT_LT(rotationDistance(r, poses[index].linear()), degToRad(0.002)) << index;
    EXPECT_NEAR(std::stod(m[1]), poses[index].translation().x(), 5e-4);
    ++index;
  }
  EXPECT_EQ(index, poses.size());
}

TEST(Motion, VplusExportErrorsAndAtomicWrite) {
  const std::vector<Isometry3> poses = {pose(600, 0, 200)};
  VplusExportOptions bad_name;
  bad_name.program_name = "9lives";
  auto name = vplusProgram(poses, bad_name);
  ASSERT_FALSE(name);
  EXPECT_NE(name.message().find("'9lives'"), std::string::npos);
  VplusExportOptions bad_speed;
  bad_speed.speed_percent = 150;
  EXPECT_FALSE(vplusProgram(poses, bad_speed));
  EXPECT_FALSE(vplusProgram(std::vector<Isometry3>{}, VplusExportOptions{}));
  const auto path = test::tempDir() / "weld.pg";
  ASSERT_TRUE(writeVplusProgram(path, poses, VplusExportOptions{}));
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, ".PROGRAM seampilot.path()");
  const Status missing = writeVplusProgram(test::tempDir() / "no" / "such.pg", poses, VplusExportOptions{});
  EXPECT_FALSE(missing);
}

TEST(Motion, PathFileRoundTripAndErrorsNameTheLine) {
  const auto path = test::tempDir() / "seam.txt";
  {
    std::ofstream out(path);
    out << "# a weld seam\n600 0 200 180 0 0\n\n  610 5 200 180 0 10  # second\n";
  }
  std::vector<int> lines;
  auto poses = readPathFile(path, &lines);
  ASSERT_TRUE(poses) << poses.message();
  ASSERT_EQ(poses->size(), 2u);
  EXPECT_EQ(lines, (std::vector<int>{2, 4}));
  const Eigen::Matrix3d expected = rotationFromSeedEuler({degToRad(180), 0, degToRad(10)});
  EXPECT_MATRIX_NEAR((*poses)[1].linear(), expected, 1e-12);
  EXPECT_MATRIX_NEAR((*poses)[1].translation(), Eigen::Vector3d(610, 5, 200), 0.0);

  const auto copy = test::tempDir() / "copy.txt";
  ASSERT_TRUE(writePathFile(copy, *poses));
  auto back = readPathFile(copy);
  ASSERT_TRUE(back);
  for (std::size_t i = 0; i < poses->size(); ++i) {
    EXPECT_MATRIX_NEAR((*back)[i].matrix(), (*poses)[i].matrix(), 1e-6);
  }

  auto expectError = [&](const std::string& text, const std::string& message) {
    {
      std::ofstream out(path);
      out << text;
    }
    auto bad = readPathFile(path);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.message().find(message), std::string::npos) << bad.message();
  };
  expectError("600 0 200 180 0 0\n600 0 200 180 0\n", "seam.txt:2: expected 6 numbers");
  expectError("# only\n\n600 0 2OO 180 0 0\n", "seam.txt:3: z '2OO' is not a number");
  expectError("600 0 200 180 0 0 7\n", "seam.txt:1: expected 6 numbers 'x y z yaw pitch roll' (mm, deg), got 7");
  expectError("# nothing\n", "seam.txt: the path file has no points");
  auto missing = readPathFile(test::tempDir() / "absent.txt");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("absent.txt: cannot open"), std::string::npos);
}

}  // namespace
}  // namespace seampilot::robot
