// seampilot-cli pose / jog / send: the PUMA 761 over the DDCMP/ALTER link, on a serial
// port or the in-process simulator. Every correction goes through the safety envelope
// (seampilot/robot/alter_client.h); every path point is checked before anything moves.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>

#include "commands.h"
#include "seampilot/core/euler.h"
#include "seampilot/robot/alter_client.h"
#include "seampilot/robot/puma_kinematics.h"
#include "seampilot/robot/puma_simulator.h"
#include "seampilot/robot/realtime.h"
#include "seampilot/robot/safety_config.h"
#include "seampilot/robot/transport.h"

namespace seampilot::cli {
namespace {

using namespace seampilot::robot;
using detail::concat;

struct ConnectionArguments {
  std::string port;
  bool simulator = false;
  bool fast = false;
  int baud = 38400;
  int data_bits = 8;
  std::string parity = "none";
  int stop_bits = 1;
  std::string flow = "none";
  double cycle_ms = 28.0;
  std::string missed = "fault";
  int fault_after = 3;
  std::string config;
  std::string safety;
  std::string sim_log;
  double timeout_s = 5.0;
  bool no_realtime = false;
};

void addConnectionOptions(CLI::App* command, ConnectionArguments& a) {
  auto* port =
      command->add_option("--port", a.port, "serial device of the controller's ALTER port (or a simulator pty)");
  auto* simulator = command->add_flag("--simulator", a.simulator, "use the in-process PUMA 761 simulator");
  port->excludes(simulator);
  command->add_flag("--fast", a.fast, "with --simulator: run in simulated time (no waiting)");
  command->add_option("--baud", a.baud, "baud rate")->capture_default_str();
  command->add_option("--data-bits", a.data_bits, "data bits (5..8)")->capture_default_str();
  command->add_option("--parity", a.parity, "parity: none odd even mark space")->capture_default_str();
  command->add_option("--stop-bits", a.stop_bits, "stop bits (1 or 2)")->capture_default_str();
  command->add_option("--flow", a.flow, "flow control: none xonxoff rtscts dtrdsr")->capture_default_str();
  command->add_option("--cycle-ms", a.cycle_ms, "ALTER cycle period in ms (must match the controller)")
      ->capture_default_str();
  command->add_option("--missed-policy", a.missed, "missed-cycle policy asked of the controller: zero hold fault")
      ->capture_default_str();
  command->add_option("--fault-after", a.fault_after, "consecutive misses that fault with --missed-policy fault")
      ->capture_default_str();
  command->add_option("--config", a.config, "PUMA configuration file (geometry, joint limits; docs/robot.md)");
  command->add_option("--safety", a.safety,
                      "safety envelope limits file (workspace box, step, speed, watchdog; config/robot/safety.conf)");
  command->add_option("--sim-log", a.sim_log, "with --simulator: write the executed trajectory to this file");
  command->add_option("--timeout", a.timeout_s, "seconds to wait for the controller at start-up")
      ->capture_default_str();
  command->add_flag("--no-realtime", a.no_realtime,
                    "keep the default scheduler while streaming (by default the cycle thread asks for SCHED_FIFO)");
}

// The controller at the other end: a serial port, or the simulator in this process.
class Connection {
 public:
  static Result<std::unique_ptr<Connection>> open(const ConnectionArguments& a) {
    if (a.port.empty() && !a.simulator) throw UsageError("give --port DEV or --simulator");
    if (a.fast && !a.simulator) throw UsageError("--fast needs --simulator");
    if (!a.sim_log.empty() && !a.simulator) throw UsageError("--sim-log needs --simulator");
    auto connection = std::unique_ptr<Connection>(new Connection());
    PumaConfig config;
    if (!a.config.empty()) {
      auto loaded = loadPumaConfig(a.config);
      if (!loaded) return loaded.status();
      config = *loaded;
    }
    connection->kinematics_ = std::make_unique<PumaKinematics>(config.geometry, config.limits);
    auto kind = parseMissedCycleKind(a.missed);
    if (!kind) throw UsageError(kind.message());
    SessionOptions session;
    session.cycle_period = fromSeconds(a.cycle_ms / 1e3);
    session.missed = {*kind, a.fault_after};
    session.connect_timeout = fromSeconds(a.timeout_s);
    if (!a.safety.empty()) {
      auto limits = loadSafetyLimits(a.safety);
      if (!limits) return limits.status();
      session.safety = *limits;
    }
    if (Status valid = session.check(); !valid) throw UsageError(valid.message());
    connection->session_ = session;
    Transport* transport = nullptr;
    const Clock* clock = nullptr;
    if (a.simulator) {
      SimulatorOptions options;
      options.geometry = config.geometry;
      options.limits = config.limits;
      options.cycle_period = session.cycle_period;
      options.trajectory_log = a.sim_log;
      if (Status valid = options.check(); !valid) return valid;
      connection->robot_ = std::make_unique<InProcessRobot>(options, a.fast);
      transport = &connection->robot_->hostTransport();
      clock = &connection->robot_->clock();
    } else {
      SerialSettings settings;
      settings.baud = a.baud;
      settings.data_bits = a.data_bits;
      settings.stop_bits = a.stop_bits;
      auto parity = parseParity(a.parity);
      if (!parity) throw UsageError(parity.message());
      auto flow = parseFlowControl(a.flow);
      if (!flow) throw UsageError(flow.message());
      settings.parity = *parity;
      settings.flow_control = *flow;
      auto port = openSerialPort(a.port, settings);
      if (!port) return port.status();
      connection->port_ = std::move(*port);
      transport = connection->port_.get();
      clock = &connection->steady_;
    }
    connection->client_ = std::make_unique<AlterClient>(*transport, *clock, session);
    if (connection->robot_) connection->client_->setIdle(connection->robot_->idle());
    if (Status connected = connection->client_->connect(); !connected) return connected;
    return connection;
  }

  AlterClient& client() { return *client_; }
  const PumaKinematics& kinematics() const { return *kinematics_; }
  const SessionOptions& session() const { return session_; }
  PumaSimulator* simulator() { return robot_ ? &robot_->simulator() : nullptr; }

 private:
  Connection() = default;
  SteadyClock steady_;
  std::unique_ptr<Transport> port_;
  std::unique_ptr<InProcessRobot> robot_;
  std::unique_ptr<PumaKinematics> kinematics_;
  std::unique_ptr<AlterClient> client_;
  SessionOptions session_;
};

// Degrees and millimetres for printing, without "-0.0000".
double clean(double value) {
  return std::abs(value) < 5e-5 ? 0.0 : value;
}

std::string formatPose(const Isometry3& pose) {
  const SeedEuler seed = seedEulerFromRotation(pose.linear());
  const VplusEuler vplus = vplusEulerFromRotation(pose.linear());
  const Eigen::Vector3d p = pose.translation().unaryExpr([](double v) { return clean(v); });
  char text[512];
  std::snprintf(text, sizeof(text),
                "W_T_F x y z yaw pitch roll: %.3f %.3f %.3f %.4f %.4f %.4f  (mm, deg; R = Rz(roll) Ry(pitch) Rx(yaw))\n"
                "V+ TRANS(%.3f, %.3f, %.3f, %.4f, %.4f, %.4f)  (R = Rz(yaw) Ry(pitch) Rz(roll))\n",
                p.x(), p.y(), p.z(), clean(radToDeg(seed.yaw)), clean(radToDeg(seed.pitch)), clean(radToDeg(seed.roll)),
                p.x(), p.y(), p.z(), clean(radToDeg(vplus.yaw)), clean(radToDeg(vplus.pitch)),
                clean(radToDeg(vplus.roll)));
  return text;
}

Joints jointsOf(const StatusMessage& status) {
  Joints q;
  for (int j = 0; j < 6; ++j) q[j] = status.joints[j];
  return q;
}

// Checks the cycle samples of a trajectory (reach, limits, singularities, joint jumps)
// and names the path point where a problem starts. `first_point` maps waypoint indices to
// the user's numbering (the approach from the current pose is waypoint 0).
Status checkTrajectory(const PumaKinematics& kinematics, const PoseTrajectory& trajectory, const Joints& start,
                       Duration period, const std::string& what,
                       const std::function<std::string(std::size_t waypoint)>& describe) {
  const auto samples = trajectory.sample(period);
  PathCheckOptions options;
  options.max_joint_step = SimulatorOptions{}.max_joint_step * 0.9;
  const auto issues = checkPath(kinematics, samples, kinematics.configurationOf(start), start, options);
  if (issues.empty()) return Status::ok();
  const auto& first = issues.front();
  const double t = std::min(trajectory.duration(), toSeconds(period) * static_cast<double>(first.index + 1));
  std::string message = first.message;
  if (const auto colon = message.find(": "); colon != std::string::npos) message = message.substr(colon + 2);
  return Status::error(concat(what, ": ", describe(trajectory.waypointAt(t)), ": ", message, " (", issues.size(),
                              " cycle target(s) affected; nothing was sent)"));
}

Status streamTrajectory(Connection& connection, const PoseTrajectory& trajectory, bool realtime, std::ostream& out) {
  TrajectoryStreamer streamer(trajectory, connection.session().cycle_period);
  // The cycle is kept by this thread: real-time priority while streaming, if the system grants it.
  std::optional<ScopedRealtime> scheduling;
  if (realtime) {
    scheduling.emplace();
    if (!scheduling->granted()) out << "warning: " << scheduling->status().message() << "\n";
  }
  auto report = connection.client().stream(streamer);
  if (!report) return report.status();
  const Isometry3 final_target = trajectory.waypoints().back();
  const double error = (report->final_pose.translation() - final_target.translation()).norm();
  char text[256];
  std::snprintf(text, sizeof(text),
                "streamed %llu cycles (%.1f ms), controller missed %u, largest step %.3f mm, retransmissions %llu, "
                "final position error %.3f mm\n",
                static_cast<unsigned long long>(report->cycles), toSeconds(connection.session().cycle_period) * 1e3,
                report->controller_missed, report->safety.largest_step,
                static_cast<unsigned long long>(report->link.retransmissions), error);
  out << text;
  out << formatPose(report->final_pose);
  return Status::ok();
}

// ---- pose ----

void addPoseCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<ConnectionArguments>();
  auto* command = app.add_subcommand("pose", "Read the robot's flange pose W_T_F, joints and state");
  addConnectionOptions(command, *args);
  command->callback([&action, args] {
    action = [args](std::ostream& out) -> Status {
      auto connection = Connection::open(*args);
      if (!connection) return connection.status();
      auto status = (*connection)->client().readStatus();
      if (!status) return status.status();
      const Joints q = jointsOf(*status);
      out << "controller: " << toString(status->state)
          << (status->fault != FaultCode::kNone ? " (" + toString(status->fault) + ")" : "") << "\n";
      out << formatPose(status->world_from_flange);
      char text[256];
      std::snprintf(text, sizeof(text), "joints (deg, DH): %.4f %.4f %.4f %.4f %.4f %.4f\n", radToDeg(q[0]),
                    radToDeg(q[1]), radToDeg(q[2]), radToDeg(q[3]), radToDeg(q[4]), radToDeg(q[5]));
      out << text << "configuration: " << toString((*connection)->kinematics().configurationOf(q)) << "\n";
      return Status::ok();
    };
  });
}

// ---- jog ----

struct JogArguments {
  ConnectionArguments connection;
  std::string frame = "world";
  double dx = 0, dy = 0, dz = 0, rx = 0, ry = 0, rz = 0;
  double speed = 20.0, acceleration = 200.0;
};

void addJogCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<JogArguments>();
  auto* command = app.add_subcommand("jog", "Move the flange by a step in the world or tool frame");
  addConnectionOptions(command, args->connection);
  command->add_option("--frame", args->frame, "world (translation added, rotation pre-multiplied) or tool")
      ->capture_default_str();
  command->add_option("--dx", args->dx, "mm");
  command->add_option("--dy", args->dy, "mm");
  command->add_option("--dz", args->dz, "mm");
  command->add_option("--rx", args->rx, "deg (rotation vector component)");
  command->add_option("--ry", args->ry, "deg");
  command->add_option("--rz", args->rz, "deg");
  command->add_option("--speed", args->speed, "mm/s")->capture_default_str();
  command->add_option("--accel", args->acceleration, "mm/s^2")->capture_default_str();
  command->callback([&action, args] {
    action = [args](std::ostream& out) -> Status {
      auto mode = parseAlterMode(args->frame, true);
      if (!mode) throw UsageError(mode.message());
      Correction step;
      step.translation = {args->dx, args->dy, args->dz};
      step.rotation = Eigen::Vector3d(degToRad(args->rx), degToRad(args->ry), degToRad(args->rz));
      if (step.isZero()) throw UsageError("the jog step is zero: give --dx/--dy/--dz/--rx/--ry/--rz");
      MotionLimits limits;
      limits.max_speed = args->speed;
      limits.max_acceleration = args->acceleration;
      if (Status valid = limits.check(); !valid) throw UsageError(valid.message());
      auto connection = Connection::open(args->connection);
      if (!connection) return connection.status();
      auto status = (*connection)->client().readStatus();
      if (!status) return status.status();
      auto trajectory = jogTrajectory(status->world_from_flange, mode->frame, step, limits);
      if (!trajectory) return trajectory.status();
      if (Status ok = checkTrajectory((*connection)->kinematics(), *trajectory, jointsOf(*status),
                                      (*connection)->session().cycle_period, "jog",
                                      [](std::size_t) { return std::string("the jog target"); });
          !ok) {
        return ok;
      }
      return streamTrajectory(**connection, *trajectory, !args->connection.no_realtime && !args->connection.fast, out);
    };
  });
}

// ---- send ----

struct SendArguments {
  ConnectionArguments connection;
  std::string path;
  double speed = 50.0, acceleration = 500.0;
  bool dry_run = false;
  std::string vplus;
  std::string program = "seampilot.path";
};

void addSendCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<SendArguments>();
  auto* command = app.add_subcommand(
      "send", "Stream a path file (x y z yaw pitch roll a line, mm/deg, flange poses W_T_F) through ALTER");
  addConnectionOptions(command, args->connection);
  command->add_option("path", args->path, "path file; '#' comments")->required();
  command->add_option("--speed", args->speed, "path speed in mm/s")->capture_default_str();
  command->add_option("--accel", args->acceleration, "acceleration in mm/s^2")->capture_default_str();
  command->add_flag("--dry-run", args->dry_run, "check the path against the robot and stop (nothing moves)");
  command->add_option("--vplus", args->vplus, "also write the path as a V+/VAL II program to this file");
  command->add_option("--program", args->program, "program name for --vplus")->capture_default_str();
  command->callback([&action, args] {
    action = [args](std::ostream& out) -> Status {
      MotionLimits limits;
      limits.max_speed = args->speed;
      limits.max_acceleration = args->acceleration;
      if (Status valid = limits.check(); !valid) throw UsageError(valid.message());
      std::vector<int> lines;
      auto points = readPathFile(args->path, &lines);
      if (!points) return points.status();
      if (!args->vplus.empty()) {
        VplusExportOptions options;
        options.program_name = args->program;
        if (Status written = writeVplusProgram(args->vplus, *points, options); !written) return written;
        out << "wrote V+ program " << args->vplus << " (" << points->size() << " locations)\n";
      }
      auto connection = Connection::open(args->connection);
      if (!connection) return connection.status();
      auto status = (*connection)->client().readStatus();
      if (!status) return status.status();
      const Joints start = jointsOf(*status);
      const PumaKinematics& kinematics = (*connection)->kinematics();
      // Every point first, by itself: reach, limits, singularities.
      const auto issues = checkPath(kinematics, *points, kinematics.configurationOf(start), start);
      if (!issues.empty()) {
        std::ostringstream message;
        message << args->path << ": " << issues.size() << " point(s) cannot be streamed, nothing was sent:";
        for (std::size_t i = 0; i < issues.size() && i < 10; ++i) {
          std::string text = issues[i].message;
          if (const auto colon = text.find(": "); colon != std::string::npos) text = text.substr(colon + 2);
          message << "\n  point " << issues[i].index << " (line " << lines[issues[i].index] << "): " << text;
        }
        return Status::error(message.str());
      }
      // Then the trajectory the robot will follow, from where it is.
      std::vector<Isometry3> waypoints = {status->world_from_flange};
      waypoints.insert(waypoints.end(), points->begin(), points->end());
      auto trajectory = PoseTrajectory::create(waypoints, limits);
      if (!trajectory) return Status::error(args->path + ": " + trajectory.message());
      const auto describe = [&](std::size_t waypoint) {
        if (waypoint == 0) return std::string("on the approach to point 0 (line ") + std::to_string(lines[0]) + ")";
        return concat("between point ", waypoint - 1, " (line ", lines[waypoint - 1], ") and point ", waypoint,
                      " (line ", lines[std::min(waypoint, lines.size() - 1)], ")");
      };
      if (Status ok = checkTrajectory(kinematics, *trajectory, start, (*connection)->session().cycle_period, args->path,
                                      describe);
          !ok) {
        return ok;
      }
      char text[512];
      std::snprintf(text, sizeof(text), "%s: %zu points checked, %.1f mm, %.2f s at %g mm/s\n", args->path.c_str(),
                    points->size(), trajectory->totalDistance(), trajectory->duration(), args->speed);
      out << text;
      if (args->dry_run) return Status::ok();
      return streamTrajectory(**connection, *trajectory, !args->connection.no_realtime && !args->connection.fast, out);
    };
  });
}

}  // namespace

void addRobotCommands(CLI::App& app, Action& action) {
  addPoseCommand(app, action);
  addJogCommand(app, action);
  addSendCommand(app, action);
}

}  // namespace seampilot::cli
