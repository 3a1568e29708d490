#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "seampilot/robot/puma_simulator.h"

namespace seampilot::robot {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

TEST(SimulatorOptions, TickLeadMustBeShorterThanTheCycle) {
  SimulatorOptions options;
  EXPECT_TRUE(options.check().isOk());
  options.tick_lead = Duration::zero();
  EXPECT_TRUE(options.check().isOk());
  options.tick_lead = -1ms;
  EXPECT_THAT(options.check().message(), HasSubstr("tick lead -1 ms"));
  options.tick_lead = options.cycle_period;
  EXPECT_THAT(options.check().message(), HasSubstr("tick lead 28 ms must be in [0, the cycle period 28 ms)"));
}

}  // namespace
}  // namespace seampilot::robot
