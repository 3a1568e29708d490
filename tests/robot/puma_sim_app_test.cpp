// The seampilot-puma-sim executable: --help documents every flag, and a host streams a jog
// through the pty it prints. The binary sits next to seampilot-cli in the build tree.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "seampilot/robot/alter_client.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;

std::filesystem::path simulatorBinary() {
  return std::filesystem::path(SEAMPILOT_CLI_PATH).parent_path() / "seampilot-puma-sim";
}

std::string runAndCapture(const std::string& command) {
  std::string output;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return output;
  char buffer[512];
  while (std::fgets(buffer, sizeof(buffer), pipe)) output += buffer;
  ::pclose(pipe);
  return output;
}

TEST(PumaSimApp, HelpDocumentsEveryFlag) {
  if (!std::filesystem::exists(simulatorBinary())) GTEST_SKIP() << "build seampilot-puma-sim first";
  const std::string help = runAndCapture(simulatorBinary().string() + " --help");
  for (const char* flag : {"--cycle-ms",
                           "--joints",
                           "--config",
                           "--flange-offset",
                           "--missed-policy",
                           "--fault-after",
                           "--watchdog-cycles",
                           "--log",
                           "--bit-error-rate",
                           "--drop-rate",
                           "--duplicate-rate",
                           "--delay-ms",
                           "--jitter-ms",
                           "--disconnect-after-bytes",
                           "--ignore-corrections",
                           "--restart-after-s",
                           "--duration-s",
                           "--retransmit-ms",
                           "--seed",
                           "--version"}) {
    EXPECT_NE(help.find(flag), std::string::npos) << flag << " missing from --help:\n" << help;
  }
  EXPECT_NE(help.find("pseudo-terminal"), std::string::npos);
}

TEST(PumaSimApp, StreamsAJogThroughThePrintedPty) {
  if (!std::filesystem::exists(simulatorBinary())) GTEST_SKIP() << "build seampilot-puma-sim first";
  const auto log = test::tempDir() / "executed.txt";
  const std::string command =
      simulatorBinary().string() + " --duration-s 2 --missed-policy zero --log " + log.string() + " 2>/dev/null";
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char line[256] = {};
  ASSERT_NE(std::fgets(line, sizeof(line), pipe), nullptr);
  std::string device(line);
  while (!device.empty() && (device.back() == '\n' || device.back() == '\r')) device.pop_back();
  ASSERT_EQ(device.rfind("/dev/pts/", 0), 0u) << device;

  {
    auto port = openSerialPort(device, SerialSettings{});
    ASSERT_TRUE(port) << port.message();
    SteadyClock clock;
    AlterClient client(**port, clock, SessionOptions{});
    ASSERT_TRUE(client.connect());
    auto status = client.readStatus();
    ASSERT_TRUE(status) << status.message();
    Correction step;
    step.translation = {0, 10, 0};
    auto jog = jogTrajectory(status->world_from_flange, AlterFrame::kWorld, step, MotionLimits{});
    ASSERT_TRUE(jog);
    TrajectoryStreamer streamer(*jog, 28ms);
    auto report = client.stream(streamer);
    ASSERT_TRUE(report) << report.message();
    EXPECT_NEAR(report->final_pose.translation().y(), status->world_from_flange.translation().y() + 10.0, 1e-3);
  }
  ::pclose(pipe);  // the simulator exits after --duration-s and writes the log
  std::ifstream in(log);
  ASSERT_TRUE(in) << log;
  std::string row, last;
  while (std::getline(in, row)) {
    if (!row.empty() && row[0] != '#') last = row;
  }
  std::istringstream fields(last);
  double time = 0, cycle = 0, x = 0, y = 0;
  fields >> time >> cycle >> x >> y;
  EXPECT_NEAR(y, 200.0, 1e-3);  // the home pose's y is 190
}

}  // namespace
}  // namespace seampilot::robot
