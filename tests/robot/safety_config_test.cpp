#include "seampilot/robot/safety_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "seampilot/robot/puma_kinematics.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using ::testing::HasSubstr;

std::filesystem::path writeConfig(const std::string& text) {
  const auto file = test::tempDir() / "safety.conf";
  std::ofstream(file) << text;
  return file;
}

TEST(SafetyConfig, TheBundledFilesHoldTheDefaults) {
  auto limits = loadSafetyLimits(test::sourceDir() / "config/robot/safety.conf");
  ASSERT_TRUE(limits) << limits.message();
  const SafetyLimits defaults;
  EXPECT_MATRIX_NEAR(limits->workspace.min(), defaults.workspace.min(), 0.0);
  EXPECT_MATRIX_NEAR(limits->workspace.max(), defaults.workspace.max(), 0.0);
  EXPECT_DOUBLE_EQ(limits->max_step, defaults.max_step);
  EXPECT_NEAR(limits->max_rotation_step, defaults.max_rotation_step, 1e-15);
  EXPECT_DOUBLE_EQ(limits->max_speed, defaults.max_speed);
  EXPECT_EQ(limits->watchdog_cycles, defaults.watchdog_cycles);
  // The arm file is the kinematics defaults, readable by loadPumaConfig (--config).
  auto arm = loadPumaConfig(test::sourceDir() / "config/robot/puma761.conf");
  ASSERT_TRUE(arm) << arm.message();
  const PumaGeometry geometry = PumaGeometry::puma760();
  EXPECT_DOUBLE_EQ(arm->geometry.a2, geometry.a2);
  EXPECT_DOUBLE_EQ(arm->geometry.d3, geometry.d3);
  EXPECT_DOUBLE_EQ(arm->geometry.d4, geometry.d4);
  EXPECT_DOUBLE_EQ(arm->geometry.flange_offset, geometry.flange_offset);
  EXPECT_MATRIX_NEAR(arm->limits.lower, JointLimits::puma761().lower, 1e-12);
  EXPECT_MATRIX_NEAR(arm->limits.upper, JointLimits::puma761().upper, 1e-12);
}

TEST(SafetyConfig, ReadsEveryKey) {
  auto limits = loadSafetyLimits(
      writeConfig("# test\nworkspace_min -500 -400 -100\nworkspace_max 900 400 800  # box\n\nmax_step 5\n"
                  "max_rotation_step 0.5\nmax_speed 100\nwatchdog_cycles 4\n"));
  ASSERT_TRUE(limits) << limits.message();
  EXPECT_MATRIX_NEAR(limits->workspace.min(), Eigen::Vector3d(-500, -400, -100), 0.0);
  EXPECT_MATRIX_NEAR(limits->workspace.max(), Eigen::Vector3d(900, 400, 800), 0.0);
  EXPECT_DOUBLE_EQ(limits->max_step, 5.0);
  EXPECT_NEAR(limits->max_rotation_step, degToRad(0.5), 1e-15);
  EXPECT_DOUBLE_EQ(limits->max_speed, 100.0);
  EXPECT_EQ(limits->watchdog_cycles, 4);
  EXPECT_NEAR(limits->translationStepLimit(std::chrono::milliseconds(28)), 2.8, 1e-12);
}

TEST(SafetyConfig, ErrorsNameTheFileLineAndKey) {
  EXPECT_THAT(loadSafetyLimits(writeConfig("max_step 5\nmax_speeed 100\n")).message(),
              HasSubstr("safety.conf:2: unknown key 'max_speeed'"));
  EXPECT_THAT(loadSafetyLimits(writeConfig("workspace_min 1 2\n")).message(),
              HasSubstr("safety.conf:1: expected 'workspace_min <x> <y> <z>'"));
  EXPECT_THAT(loadSafetyLimits(writeConfig("max_step five\n")).message(), HasSubstr("expected 'max_step <number>'"));
  EXPECT_THAT(loadSafetyLimits(writeConfig("max_step -1\n")).message(), HasSubstr("max step must be positive"));
  EXPECT_THAT(loadSafetyLimits(writeConfig("watchdog_cycles 2.5\n")).message(), HasSubstr("not a whole number"));
  EXPECT_THAT(loadSafetyLimits(writeConfig("watchdog_cycles 0\n")).message(), HasSubstr("watchdog cycles"));
  EXPECT_THAT(loadSafetyLimits(writeConfig("workspace_min 0 0 2000\n")).message(),
              HasSubstr("workspace_min z 2000 is not below workspace_max 1500"));
  EXPECT_THAT(loadSafetyLimits(test::tempDir() / "missing.conf").message(), HasSubstr("missing.conf: cannot open"));
}

}  // namespace
}  // namespace seampilot::robot
