// Time for the robot layer. Link timers, ALTER cycles and the watchdog read a Clock, so
// tests drive them with a ManualClock (simulated time, no sleeping) and the tools with
// the steady clock.
#pragma once

#include <atomic>
#include <chrono>

namespace seampilot::robot {

using Duration = std::chrono::nanoseconds;
using TimePoint = std::chrono::steady_clock::time_point;

class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual TimePoint now() const = 0;
  // False for a simulated clock: waiting on it would never end, so I/O must not block.
  [[nodiscard]] virtual bool isRealTime() const = 0;
};

class SteadyClock final : public Clock {
 public:
  [[nodiscard]] TimePoint now() const override { return std::chrono::steady_clock::now(); }
  [[nodiscard]] bool isRealTime() const override { return true; }
};

// Starts at an arbitrary fixed time point and moves only when told to. Thread-safe.
class ManualClock final : public Clock {
 public:
  [[nodiscard]] TimePoint now() const override { return TimePoint(Duration(ticks_.load())); }
  [[nodiscard]] bool isRealTime() const override { return false; }
  void advance(Duration step) { ticks_ += step.count(); }

 private:
  std::atomic<Duration::rep> ticks_{Duration(std::chrono::hours(1)).count()};
};

inline double toSeconds(Duration duration) {
  return std::chrono::duration<double>(duration).count();
}
inline Duration fromSeconds(double seconds) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(seconds));
}

}  // namespace seampilot::robot
