#include "seampilot/robot/realtime.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdlib>

#include "seampilot/core/error.h"

namespace seampilot::robot {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

int currentPolicy() {
  int policy = 0;
  sched_param parameters{};
  pthread_getschedparam(pthread_self(), &policy, &parameters);
  return policy;
}

TEST(ScopedRealtime, GrantedSwitchesToFifoAndRestoresTheDefaultAfterwards) {
  ASSERT_EQ(currentPolicy(), SCHED_OTHER);
  {
    ScopedRealtime scheduling(RealtimeRequest{40, false});
    if (!scheduling.granted()) GTEST_SKIP() << "not permitted here: " << scheduling.status().message();
    EXPECT_EQ(currentPolicy(), SCHED_FIFO);
    EXPECT_EQ(describeThreadScheduling(), "SCHED_FIFO priority 40");
  }
  EXPECT_EQ(currentPolicy(), SCHED_OTHER);
  EXPECT_THAT(describeThreadScheduling(), StartsWith("SCHED_OTHER nice "));
}

// In a child process: drop the privilege (an unprivileged user with an rtprio limit of 0),
// ask, and exit 0 when the refusal says why and how to grant it and nothing changed.
[[noreturn]] void askWithoutPrivilege() {
  const rlimit no_realtime{0, 0};
  setrlimit(RLIMIT_RTPRIO, &no_realtime);
  if (geteuid() == 0 && setuid(65534) != 0) std::_Exit(3);  // nobody: no CAP_SYS_NICE
  const ScopedRealtime scheduling;
  const std::string& message = scheduling.status().message();
  const bool ok = !scheduling.granted() && currentPolicy() == SCHED_OTHER &&
                  message.find("SCHED_FIFO priority 50") != std::string::npos &&
                  message.find("CAP_SYS_NICE") != std::string::npos && message.find("rtprio") != std::string::npos;
  std::_Exit(ok ? 0 : 1);
}

TEST(ScopedRealtime, RefusalSaysWhyAndChangesNothing) {
  EXPECT_EXIT(askWithoutPrivilege(), ::testing::ExitedWithCode(0), "");
}

TEST(ScopedRealtime, PriorityOutsideTheFifoRangeIsABrokenContract) {
  EXPECT_THROW(ScopedRealtime(RealtimeRequest{0, false}), ContractError);
  EXPECT_THROW(ScopedRealtime(RealtimeRequest{100, false}), ContractError);
}

}  // namespace
}  // namespace seampilot::robot
