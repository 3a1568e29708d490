// Real-time scheduling for the threads that keep the ALTER cycle (issue 5 §8): the host's
// streaming thread and the controller simulator. Under the default scheduler a thread that
// wakes for a 28 ms cycle competes with every build and test on the machine; SCHED_FIFO lets
// it preempt them. Linux grants it to root, to CAP_SYS_NICE, or up to the `rtprio` limit
// (/etc/security/limits.conf); when it is refused the caller runs on as before and tells the
// user why (docs/robot.md "Real-time scheduling").
#pragma once

#include <string>

#include "seampilot/core/error.h"

namespace seampilot::robot {

struct RealtimeRequest {
  int priority = 50;         // SCHED_FIFO 1..99; 50 is the level of the kernel's interrupt threads
  bool lock_memory = false;  // mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the cycle
};

// The calling thread's scheduling, in words ("SCHED_FIFO priority 50", "SCHED_OTHER nice 0").
std::string describeThreadScheduling();

// Switches the calling thread to SCHED_FIFO for as long as the object lives and restores the
// previous policy afterwards. Never throws for a refusal: status() says what happened.
class ScopedRealtime {
 public:
  explicit ScopedRealtime(const RealtimeRequest& request = {});
  ~ScopedRealtime();
  ScopedRealtime(const ScopedRealtime&) = delete;
  ScopedRealtime& operator=(const ScopedRealtime&) = delete;

  // ok when granted; otherwise the reason and how to grant it.
  [[nodiscard]] const Status& status() const { return status_; }
  [[nodiscard]] bool granted() const { return status_.isOk(); }

 private:
  Status status_ = Status::ok();
  bool restore_ = false;
  bool unlock_memory_ = false;
  int previous_policy_ = 0;
  int previous_priority_ = 0;
};

}  // namespace seampilot::robot
