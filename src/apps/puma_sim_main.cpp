// seampilot-puma-sim: the PUMA 761 controller simulator on a pseudo-terminal. It prints the
// device path for `seampilot-cli send --port`, plays the controller side of the
// DDCMP/ALTER link (docs/alter-protocol.md), integrates the corrections on the kinematic
// model and logs the executed trajectory. Flags inject line faults and choose the
// missed-cycle behaviour.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <optional>
#include <sstream>

#include "seampilot/core/transform.h"
#include "seampilot/robot/mock_serial.h"
#include "seampilot/robot/puma_simulator.h"
#include "seampilot/robot/realtime.h"

namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) {
  g_stop = true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace seampilot;
  using namespace seampilot::robot;
  CLI::App app{
      "seampilot-puma-sim: plays the PUMA 761 controller side of the DDCMP/ALTER link on a\n"
      "pseudo-terminal and prints the device path to give to seampilot-cli --port.\n"
      "The ALTER payload is SeamPilot's project-defined one (docs/alter-protocol.md).\n"
      "Stop with Ctrl-C; the executed trajectory is written to --log at the end of every\n"
      "ALTER run and on exit."};
  app.set_version_flag("--version", "seampilot-puma-sim 0.1.0");

  double cycle_ms = 28.0;
  std::string joints_text;
  std::string config_path;
  double flange_offset = -1.0;
  std::string missed = "host";
  int fault_after = 3;
  int watchdog_cycles = 36;
  std::string log_path;
  double bit_error_rate = 0.0, drop_rate = 0.0, duplicate_rate = 0.0, delay_ms = 0.0, jitter_ms = 0.0;
  long long disconnect_after = -1;
  double ignore_rate = 0.0;
  double restart_after_s = 0.0;
  double duration_s = 0.0;
  double retransmit_ms = 20.0;
  std::uint64_t seed = 1;

  app.add_option("--cycle-ms", cycle_ms, "ALTER trajectory cycle period in milliseconds (1..1000)")
      ->capture_default_str();
  app.add_option("--joints", joints_text,
                 "initial joint angles, six numbers in degrees (DH convention, docs/robot.md); "
                 "default: a weld-ready pose near (750, 190, 0) mm, flange pointing down");
  app.add_option("--config", config_path,
                 "PUMA configuration file (a2 a3 d3 d4 flange_offset, 'limit J lower upper'; docs/robot.md)");
  app.add_option("--flange-offset", flange_offset, "flange offset d6 along z6 in mm (overrides --config; default 125)");
  app.add_option("--missed-policy", missed,
                 "what a cycle without a timely correction does: host (use the policy the host asks for), "
                 "zero (no motion), hold (repeat the last increment), fault (no motion; --fault-after "
                 "consecutive misses fault)")
      ->check(CLI::IsMember({"host", "zero", "hold", "fault"}))
      ->capture_default_str();
  app.add_option("--fault-after", fault_after, "consecutive missed cycles that fault with --missed-policy fault")
      ->check(CLI::Range(1, 255))
      ->capture_default_str();
  app.add_option("--watchdog-cycles", watchdog_cycles,
                 "consecutive missed cycles that fault with any policy (controller watchdog)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--log", log_path, "file for the executed trajectory (one line per cycle, written atomically)");
  app.add_option("--bit-error-rate", bit_error_rate, "line fault: probability that each bit is flipped (both ways)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--drop-rate", drop_rate, "line fault: probability that a byte is lost (both ways)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--duplicate-rate", duplicate_rate, "line fault: probability that a byte arrives twice (both ways)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--delay-ms", delay_ms, "line fault: latency added to every byte the controller receives")
      ->check(CLI::Range(0.0, 10000.0));
  app.add_option("--jitter-ms", jitter_ms, "line fault: extra random latency, uniform in [0, jitter]")
      ->check(CLI::Range(0.0, 10000.0));
  app.add_option("--disconnect-after-bytes", disconnect_after,
                 "line fault: the controller's line dies after writing this many bytes");
  app.add_option("--ignore-corrections", ignore_rate,
                 "treat this share of the corrections as not received (plays the missed-cycle policy)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--restart-after-s", restart_after_s,
                 "controller restart (ALTER ends, DDCMP starts over) after this many seconds; 0 = never")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--duration-s", duration_s, "exit after this many seconds; 0 = run until Ctrl-C")
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--retransmit-ms", retransmit_ms, "DDCMP retransmit timeout in milliseconds")
      ->check(CLI::Range(1.0, 60000.0))
      ->capture_default_str();
  bool no_realtime = false;
  app.add_flag("--no-realtime", no_realtime,
               "keep the default scheduler (by default the controller thread asks for SCHED_FIFO priority 50)");
  app.add_option("--seed", seed, "seed for the fault injection and --ignore-corrections")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error) == 0 ? 0 : 2;
  }

  SimulatorOptions options;
  options.cycle_period = fromSeconds(cycle_ms / 1e3);
  options.host_watchdog_cycles = watchdog_cycles;
  options.ignore_correction_rate = ignore_rate;
  options.seed = seed;
  options.link.retransmit_timeout = fromSeconds(retransmit_ms / 1e3);
  options.trajectory_log = log_path;
  if (!config_path.empty()) {
    auto config = loadPumaConfig(config_path);
    if (!config) {
      std::cerr << "seampilot-puma-sim: " << config.message() << "\n";
      return 1;
    }
    options.geometry = config->geometry;
    options.limits = config->limits;
  }
  if (flange_offset >= 0.0) options.geometry.flange_offset = flange_offset;
  if (!joints_text.empty()) {
    std::istringstream in(joints_text);
    Joints joints;
    for (int j = 0; j < 6; ++j) {
      double value = 0;
      if (!(in >> value)) {
        std::cerr << "seampilot-puma-sim: --joints needs six numbers in degrees, got '" << joints_text << "'\n";
        return 2;
      }
      joints[j] = degToRad(value);
    }
    options.initial_joints = joints;
  }
  if (missed != "host") {
    options.missed_override = MissedCyclePolicy{*parseMissedCycleKind(missed), fault_after};
  }
  if (Status valid = options.check(); !valid) {
    std::cerr << "seampilot-puma-sim: " << valid.message() << "\n";
    return 1;
  }

  auto pty = PtyPair::create();
  if (!pty) {
    std::cerr << "seampilot-puma-sim: " << pty.message() << "\n";
    return 1;
  }
  SteadyClock clock;
  FaultConfig faults;
  faults.bit_error_rate = bit_error_rate;
  faults.drop_rate = drop_rate;
  faults.duplicate_rate = duplicate_rate;
  FaultConfig incoming = faults;
  incoming.delay = fromSeconds(delay_ms / 1e3);
  incoming.jitter = fromSeconds(jitter_ms / 1e3);
  FaultConfig outgoing = faults;
  if (disconnect_after >= 0) outgoing.disconnect_after_bytes = static_cast<std::uint64_t>(disconnect_after);
  FaultInjectingTransport line((*pty)->master(), clock, incoming, outgoing, seed);
  PumaSimulator simulator(line, clock, options);

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::cout << (*pty)->slavePath() << std::endl;
  std::cerr << "seampilot-puma-sim: controller on " << (*pty)->slavePath() << " (cycle " << cycle_ms
            << " ms); connect with: seampilot-cli send --port " << (*pty)->slavePath() << " path.txt" << std::endl;

  // The controller keeps the cycle: real-time priority when the system grants it.
  std::optional<ScopedRealtime> scheduling;
  if (!no_realtime) {
    scheduling.emplace();
    if (!scheduling->granted()) std::cerr << "seampilot-puma-sim: warning: " << scheduling->status().message() << "\n";
  }
  std::cerr << "seampilot-puma-sim: controller thread " << describeThreadScheduling() << std::endl;
  const TimePoint started = clock.now();
  const TimePoint end = duration_s > 0 ? started + fromSeconds(duration_s) : TimePoint::max();
  TimePoint restart_at = restart_after_s > 0 ? started + fromSeconds(restart_after_s) : TimePoint::max();
  while (!g_stop && clock.now() < end) {
    simulator.run(g_stop, std::min(end, restart_at));
    if (clock.now() >= restart_at) {
      std::cerr << "seampilot-puma-sim: controller restart (fault injection)" << std::endl;
      simulator.restart();
      restart_at = TimePoint::max();
    }
  }
  if (!log_path.empty()) {
    if (Status written = simulator.writeTrajectoryLog(log_path); !written) {
      std::cerr << "seampilot-puma-sim: " << written.message() << "\n";
      return 1;
    }
  }
  const auto& counters = simulator.counters();
  std::cerr << "seampilot-puma-sim: " << counters.alter_runs << " ALTER runs, " << counters.cycles << " cycles, "
            << counters.missed << " missed, " << counters.faults << " faults, " << counters.link_restarts
            << " link restarts" << (simulator.lineError().empty() ? "" : ", line: " + simulator.lineError()) << "\n";
  return 0;
}
