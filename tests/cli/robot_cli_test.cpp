// seampilot-cli pose / jog / send in process, against the in-process simulator (simulated
// time) and against the simulator on a pseudo-terminal (real time).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

#include "cli_runner.h"
#include "seampilot/cli/cli.h"
#include "seampilot/robot/puma_simulator.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using test::CliRun;
CliRun cli(const std::vector<std::string>& args) {
  return test::runCli(args);
}

std::filesystem::path writeFile(const std::string& name, const std::string& text) {
  const auto path = test::tempDir() / name;
  std::ofstream(path) << text;
  return path;
}

// The simulator's home flange pose is (749.264, 190, 13.652) mm, pointing down.
const char* kSeam =
    "# a short seam from the home pose\n"
    "749.264 190 13.652 180 0 0\n"
    "760 220 15 180 0 5\n"
    "\n"
    "770 260 20 180 0 10  # last\n";

std::vector<double> lastLogLine(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') last = line;
  }
  std::istringstream fields(last);
  std::vector<double> values;
  for (double value; fields >> value;) values.push_back(value);
  return values;
}

TEST(RobotCli, PoseFromTheSimulator) {
  const CliRun run = cli({"pose", "--simulator", "--fast"});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("controller: idle"));
  EXPECT_THAT(run.out, HasSubstr("W_T_F x y z yaw pitch roll: 749.264 190.000 13.652"));
  EXPECT_THAT(run.out, HasSubstr("V+ TRANS(749.264, 190.000, 13.652, "));
  EXPECT_THAT(run.out, HasSubstr("joints (deg, DH): 0.0000 -60.0000 15.0000 0.0000 45.0000 0.0000"));
  EXPECT_THAT(run.out, HasSubstr("configuration: left up noflip"));
}

TEST(RobotCli, JogInTheToolFrame) {
  // The flange z axis points down: +10 mm along it lowers the flange.
  const CliRun run = cli({"jog", "--simulator", "--fast", "--frame", "tool", "--dz", "10", "--speed", "40"});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("W_T_F x y z yaw pitch roll: 749.264 190.000 3.652"));
  EXPECT_THAT(run.out, HasSubstr("controller missed 0"));
}

// --safety: a workspace box whose floor is at z = 8 mm; the flange starts at z = 13.652 mm.
// A 10 mm jog down would leave the box: the envelope stops it, the robot stays inside.
TEST(RobotCli, SafetyFileBoundsTheJog) {
  const auto limits = test::tempDir() / "safety.conf";
  {
    std::ofstream file(limits);
    file << "workspace_min -1400 -1400 8\nworkspace_max 1400 1400 1500\n";
  }
  const CliRun run = cli(
      {"jog", "--simulator", "--fast", "--frame", "tool", "--dz", "10", "--speed", "40", "--safety", limits.string()});
  EXPECT_NE(run.code, 0) << run.out;
  EXPECT_THAT(run.err + run.out, HasSubstr("workspace"));
  const CliRun bad = cli({"pose", "--simulator", "--fast", "--safety", (test::tempDir() / "none.conf").string()});
  EXPECT_EQ(bad.code, 1);
  EXPECT_THAT(bad.err, HasSubstr("none.conf"));
}

TEST(RobotCli, SendStreamsThePathAndLogsTheTrajectory) {
  const auto path = writeFile("seam.txt", kSeam);
  const auto log = test::tempDir() / "executed.txt";
  const CliRun run = cli({"send", "--simulator", "--fast", "--sim-log", log.string(), path.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("3 points checked"));
  EXPECT_THAT(run.out, HasSubstr("final position error 0.000 mm"));
  EXPECT_THAT(run.out, HasSubstr("W_T_F x y z yaw pitch roll: 770.000 260.000 20.000"));
  const auto last = lastLogLine(log);
  ASSERT_GE(last.size(), 5u);
  EXPECT_NEAR(last[2], 770.0, 0.01);
  EXPECT_NEAR(last[3], 260.0, 0.01);
  EXPECT_NEAR(last[4], 20.0, 0.01);
}

TEST(RobotCli, DryRunChecksAndExportsVplusWithoutMoving) {
  const auto path = writeFile("seam.txt", kSeam);
  const auto program = test::tempDir() / "seam.pg";
  const CliRun run = cli(
      {"send", "--simulator", "--fast", "--dry-run", "--vplus", program.string(), "--program", "seam1", path.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("wrote V+ program"));
  EXPECT_THAT(run.out, HasSubstr("3 points checked"));
  EXPECT_THAT(run.out, Not(HasSubstr("streamed")));
  std::ifstream in(program);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr(".PROGRAM seam1()"));
  EXPECT_THAT(text.str(), HasSubstr("SET p = TRANS(770.000, 260.000, 20.000, "));
  EXPECT_THAT(text.str(), HasSubstr("MOVES p\n.END\n"));
}

TEST(RobotCli, PathFileErrorsNameTheFileAndLine) {
  const auto path = writeFile("bad.txt", "749 190 13 180 0 0\n# comment\n760 220 fifteen 180 0 5\n");
  const CliRun run = cli({"send", "--simulator", "--fast", path.string()});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("bad.txt:3: z 'fifteen' is not a number"));
}

TEST(RobotCli, UnreachableAndSingularPointsAreReportedBeforeAnythingMoves) {
  const auto path = writeFile("far.txt",
                              "749.264 190 13.652 180 0 0\n"
                              "# out of reach\n"
                              "2500 190 13.652 180 0 0\n"
                              "770 260 20 180 0 10\n");
  const auto log = test::tempDir() / "executed.txt";
  const CliRun run = cli({"send", "--simulator", "--fast", "--sim-log", log.string(), path.string()});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("far.txt: 1 point(s) cannot be streamed, nothing was sent"));
  EXPECT_THAT(run.err, HasSubstr("point 1 (line 3): out of reach"));
  EXPECT_FALSE(std::filesystem::exists(log));  // no ALTER ran

  // On the way to a flange pointing along +x the wrist straightens (theta5 -> 0).
  const auto singular = writeFile("wrist.txt", "749.264 190 13.652 180 0 0\n1249.264 190 -125 180 -90 0\n");
  const CliRun wrist = cli({"send", "--simulator", "--fast", singular.string()});
  EXPECT_EQ(wrist.code, 1);
  EXPECT_THAT(wrist.err, HasSubstr("between point 0 (line 1) and point 1 (line 2): near the wrist singularity"));
  EXPECT_THAT(wrist.err, HasSubstr("nothing was sent"));
}

TEST(RobotCli, UsageAndConnectionErrors) {
  const auto path = writeFile("seam.txt", kSeam);
  CliRun run = cli({"send", path.string()});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("give --port DEV or --simulator"));
  run = cli({"send", "--simulator", "--port", "/dev/ttyS0", path.string()});
  EXPECT_EQ(run.code, 2);
  run = cli({"pose", "--port", "/dev/seampilot-no-such-port"});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("/dev/seampilot-no-such-port: no such serial port"));
  run = cli({"pose", "--port", "/dev/null", "--parity", "sometimes"});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("parity 'sometimes'"));
  run = cli({"jog", "--simulator", "--fast"});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("the jog step is zero"));
  run = cli({"jog", "--simulator", "--fast", "--frame", "base", "--dx", "1"});
  EXPECT_EQ(run.code, 2);
  run = cli({"pose", "--port", "/dev/null", "--fast"});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("--fast needs --simulator"));
  run = cli({"send", "--simulator", "--fast", "--speed", "0", path.string()});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("max speed must be positive"));
  run = cli({"send", "--simulator", "--fast", (test::tempDir() / "none.txt").string()});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("none.txt: cannot open the path file"));
}

TEST(RobotCli, SendThroughThePtySimulator) {
  auto pty = robot::PtyPair::create();
  ASSERT_TRUE(pty) << pty.message();
  robot::SteadyClock clock;
  robot::PumaSimulator simulator((*pty)->master(), clock, robot::SimulatorOptions{});
  std::atomic<bool> stop{false};
  std::thread controller([&] { simulator.run(stop); });
  const auto path = writeFile("seam.txt", kSeam);
  const CliRun run = cli({"send", "--port", (*pty)->slavePath(), "--speed", "100", path.string()});
  stop = true;
  controller.join();
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("W_T_F x y z yaw pitch roll: 770.000 260.000 20.000"));
  EXPECT_LT((simulator.pose().translation() - Eigen::Vector3d(770, 260, 20)).norm(), 0.01);
}

}  // namespace
}  // namespace seampilot
