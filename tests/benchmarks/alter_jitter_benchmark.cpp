// ALTER cycle jitter over a pseudo-terminal (issue 5 §8): the controller simulator plays
// the PUMA in its own thread on a pty, the host streams a slow oscillation through
// AlterClient (every correction through the safety envelope) for N cycles, and the
// program reports the period error of the controller's ticks and of the CYCLE arrivals
// at the host (p50 / p99 / max), cycles off by more than 1 ms, and missed cycles.
//
//   alter_jitter_benchmark [--cycles 2000] [--cycle-ms 28] [--no-realtime]
//
// Both threads ask for SCHED_FIFO as seampilot-puma-sim and `seampilot-cli send` do;
// --no-realtime measures the default scheduler. The header says what each thread got.
//
// Target (issue 5): p99 within 1 ms of the period and no missed cycle on an idle machine.
// A plain program, not a Google Benchmark: one long real-time run is the measurement.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "seampilot/robot/alter_client.h"
#include "seampilot/robot/puma_simulator.h"
#include "seampilot/robot/realtime.h"
#include "seampilot/robot/transport.h"

namespace seampilot::robot {
namespace {

constexpr double kPi = 3.14159265358979323846;

// y(t) = start + amplitude * sin(2 pi t / period): about 31 mm/s at most, well inside the
// envelope, for exactly `cycles` targets.
class Oscillation final : public MotionSource {
 public:
  Oscillation(const Isometry3& start, std::uint64_t cycles, double cycle_s)
      : start_(start), cycles_(cycles), cycle_s_(cycle_s) {}
  std::optional<Isometry3> next(const Isometry3&) override {
    ++count_;
    const double t = static_cast<double>(count_) * cycle_s_;
    Isometry3 target = start_;
    target.translation().y() += 20.0 * std::sin(2.0 * kPi * t / 4.0);
    return target;
  }
  [[nodiscard]] bool finished() const override { return count_ >= cycles_; }
  void requestStop() override { cycles_ = count_; }
  [[nodiscard]] double progress() const override { return static_cast<double>(count_) / cycles_; }

 private:
  Isometry3 start_;
  std::uint64_t cycles_;
  std::uint64_t count_ = 0;
  double cycle_s_;
};

struct Stats {
  double p50 = 0, p99 = 0, max = 0;
  std::size_t over_1ms = 0;
  std::size_t samples = 0;
};

Stats periodErrors(const std::vector<double>& times_s, double period_ms) {
  std::vector<double> error_ms;
  for (std::size_t i = 1; i < times_s.size(); ++i) {
    error_ms.push_back(std::abs((times_s[i] - times_s[i - 1]) * 1e3 - period_ms));
  }
  Stats stats;
  if (error_ms.empty()) return stats;
  std::sort(error_ms.begin(), error_ms.end());
  stats.samples = error_ms.size();
  stats.p50 = error_ms[error_ms.size() / 2];
  stats.p99 = error_ms[std::min(error_ms.size() - 1, error_ms.size() * 99 / 100)];
  stats.max = error_ms.back();
  stats.over_1ms =
      static_cast<std::size_t>(std::count_if(error_ms.begin(), error_ms.end(), [](double e) { return e > 1.0; }));
  return stats;
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

int run(int argc, char** argv) {
  std::uint64_t cycles = 2000;
  double cycle_ms = 28.0;
  bool realtime = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--no-realtime") == 0) {
      realtime = false;
    } else if (i + 1 < argc && std::strcmp(argv[i], "--cycles") == 0) {
      cycles = std::strtoull(argv[++i], nullptr, 10);
    } else if (i + 1 < argc && std::strcmp(argv[i], "--cycle-ms") == 0) {
      cycle_ms = std::strtod(argv[++i], nullptr);
    } else {
      std::fprintf(stderr, "usage: %s [--cycles N] [--cycle-ms T] [--no-realtime]\n", argv[0]);
      return 2;
    }
  }
  if (cycles < 10 || !(cycle_ms >= 1.0)) {
    std::fprintf(stderr, "need --cycles >= 10 and --cycle-ms >= 1\n");
    return 2;
  }
  const std::string load_before = loadAverage();
  const Duration period = fromSeconds(cycle_ms / 1e3);

  auto pty = PtyPair::create();
  if (!pty) {
    std::fprintf(stderr, "%s\n", pty.message().c_str());
    return 1;
  }
  SteadyClock clock;
  SimulatorOptions simulator_options;
  simulator_options.cycle_period = period;
  const TimePoint simulator_origin = clock.now();  // the simulator's sample times count from here
  PumaSimulator simulator((*pty)->master(), clock, simulator_options);
  std::atomic<bool> stop{false};
  std::string controller_scheduling;
  std::atomic<bool> controller_ready{false};
  std::thread controller([&] {
    std::optional<ScopedRealtime> scheduling;
    if (realtime) scheduling.emplace();
    controller_scheduling = describeThreadScheduling();
    controller_ready = true;
    simulator.run(stop);
  });
  while (!controller_ready) std::this_thread::yield();
  std::optional<ScopedRealtime> host_realtime;
  if (realtime) host_realtime.emplace();
  const std::string host_scheduling = describeThreadScheduling();

  int exit_code = 0;
  std::vector<double> arrivals_s;
  arrivals_s.reserve(cycles + 16);
  std::vector<std::pair<std::uint32_t, double>> arrival_by_cycle;  // CYCLE number, s since simulator_origin
  arrival_by_cycle.reserve(cycles + 16);
  std::optional<StreamReport> report;
  {
    auto port = openSerialPort((*pty)->slavePath(), SerialSettings{});
    if (!port) {
      std::fprintf(stderr, "%s\n", port.message().c_str());
      exit_code = 1;
    } else {
      SessionOptions session;
      session.cycle_period = period;
      // Zero increment: a missed cycle is counted, not turned into a fault that ends the run.
      session.missed = {MissedCycleKind::kZeroIncrement, 3};
      AlterClient client(**port, clock, session);
      auto status = Status::ok();
      if (Status connected = client.connect(); !connected) status = connected;
      std::optional<Isometry3> start;
      if (status) {
        auto read = client.readStatus();
        if (read)
          start = read->world_from_flange;
        else
          status = read.status();
      }
      if (status) {
        Oscillation source(*start, cycles, cycle_ms / 1e3);
        const TimePoint t0 = clock.now();
        StreamCallbacks callbacks;
        callbacks.on_cycle = [&](const CycleMessage& cycle, double) {
          const TimePoint now = clock.now();
          arrivals_s.push_back(toSeconds(now - t0));
          arrival_by_cycle.emplace_back(cycle.cycle, toSeconds(now - simulator_origin));
        };
        auto streamed = client.stream(source, callbacks);
        if (streamed)
          report = *streamed;
        else
          status = streamed.status();
      }
      if (!status) {
        std::fprintf(stderr, "stream failed: %s\n", status.message().c_str());
        exit_code = 1;
      }
    }
  }
  stop = true;
  controller.join();

  std::vector<double> ticks_s;
  for (const auto& sample : simulator.executed()) ticks_s.push_back(sample.time);
  // The first executed sample is the ALTER start; the ticks after it are the cycles.
  const Stats controller_stats = periodErrors(ticks_s, cycle_ms);
  const Stats host_stats = periodErrors(arrivals_s, cycle_ms);
  // Latency from the controller's tick to the host having answered that CYCLE (pty both ways
  // plus the host's work): what the period errors of the two ends differ by.
  std::vector<double> latency_ms;
  {
    std::vector<double> tick_by_cycle;
    for (const auto& sample : simulator.executed()) {
      if (sample.cycle >= tick_by_cycle.size()) tick_by_cycle.resize(sample.cycle + 1, -1.0);
      tick_by_cycle[sample.cycle] = sample.time;
    }
    for (const auto& [cycle, arrival] : arrival_by_cycle) {
      if (cycle < tick_by_cycle.size() && tick_by_cycle[cycle] >= 0.0)
        latency_ms.push_back((arrival - tick_by_cycle[cycle]) * 1e3);
    }
    std::sort(latency_ms.begin(), latency_ms.end());
  }
  std::printf("ALTER jitter over a pty: %llu cycles of %.1f ms requested, load average before %s, after %s\n",
              static_cast<unsigned long long>(cycles), cycle_ms, load_before.c_str(), loadAverage().c_str());
  std::printf("scheduling: controller thread %s, host thread %s\n", controller_scheduling.c_str(),
              host_scheduling.c_str());
  if (host_realtime && !host_realtime->granted()) std::printf("%s\n", host_realtime->status().message().c_str());
  std::printf("| where | intervals | p50 (ms) | p99 (ms) | max (ms) | > 1 ms |\n|---|---|---|---|---|---|\n");
  std::printf("| controller ticks (simulator) | %zu | %.3f | %.3f | %.3f | %zu |\n", controller_stats.samples,
              controller_stats.p50, controller_stats.p99, controller_stats.max, controller_stats.over_1ms);
  std::printf("| CYCLE arrivals at the host | %zu | %.3f | %.3f | %.3f | %zu |\n", host_stats.samples, host_stats.p50,
              host_stats.p99, host_stats.max, host_stats.over_1ms);
  if (!latency_ms.empty()) {
    std::printf("| tick -> CYCLE answered at the host (latency) | %zu | %.3f | %.3f | %.3f | %zu |\n",
                latency_ms.size(), latency_ms[latency_ms.size() / 2],
                latency_ms[std::min(latency_ms.size() - 1, latency_ms.size() * 99 / 100)], latency_ms.back(),
                static_cast<std::size_t>(
                    std::count_if(latency_ms.begin(), latency_ms.end(), [](double l) { return l > 1.0; })));
  }
  const auto& counters = simulator.counters();
  std::printf("missed cycles (controller): %llu, late corrections: %llu, corrections applied: %llu",
              static_cast<unsigned long long>(counters.missed),
              static_cast<unsigned long long>(counters.late_corrections),
              static_cast<unsigned long long>(counters.corrections_applied));
  if (report) {
    std::printf(", host cycles answered: %llu, holds: %llu, retransmissions: %llu, largest step %.3f mm\n",
                static_cast<unsigned long long>(report->cycles), static_cast<unsigned long long>(report->holds),
                static_cast<unsigned long long>(report->link.retransmissions), report->safety.largest_step);
  } else {
    std::printf("\n");
  }
  return exit_code;
}

}  // namespace
}  // namespace seampilot::robot

int main(int argc, char** argv) {
  return seampilot::robot::run(argc, argv);
}
