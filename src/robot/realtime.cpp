#include "seampilot/robot/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstring>

namespace seampilot::robot {

using detail::concat;

std::string describeThreadScheduling() {
  int policy = 0;
  sched_param parameters{};
  if (pthread_getschedparam(pthread_self(), &policy, &parameters) != 0) return "unknown scheduling";
  switch (policy) {
    case SCHED_FIFO:
      return concat("SCHED_FIFO priority ", parameters.sched_priority);
    case SCHED_RR:
      return concat("SCHED_RR priority ", parameters.sched_priority);
    default:
      errno = 0;
      const int nice = getpriority(PRIO_PROCESS, 0);
      return concat("SCHED_OTHER nice ", errno == 0 ? nice : 0);
  }
}

ScopedRealtime::ScopedRealtime(const RealtimeRequest& request) {
  SP_CHECK(
      request.priority >= sched_get_priority_min(SCHED_FIFO) && request.priority <= sched_get_priority_max(SCHED_FIFO),
      concat("SCHED_FIFO priority ", request.priority, " is outside ", sched_get_priority_min(SCHED_FIFO), "..",
             sched_get_priority_max(SCHED_FIFO)));
  sched_param previous{};
  if (pthread_getschedparam(pthread_self(), &previous_policy_, &previous) != 0) {
    status_ = Status::error("real-time scheduling: cannot read this thread's scheduling");
    return;
  }
  previous_priority_ = previous.sched_priority;
  sched_param wanted{};
  wanted.sched_priority = request.priority;
  if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &wanted); error != 0) {
    status_ = Status::error(concat("real-time scheduling (SCHED_FIFO priority ", request.priority,
                                   ") refused: ", std::strerror(error),
                                   "; cycle timing then depends on the machine's load (run as root, grant "
                                   "CAP_SYS_NICE, or set an rtprio limit in /etc/security/limits.conf)"));
    return;
  }
  restore_ = true;
  if (request.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) == 0) unlock_memory_ = true;
}

ScopedRealtime::~ScopedRealtime() {
  if (unlock_memory_) munlockall();
  if (!restore_) return;
  sched_param previous{};
  previous.sched_priority = previous_priority_;
  pthread_setschedparam(pthread_self(), previous_policy_, &previous);
}

}  // namespace seampilot::robot
