// The robot panel: connection (serial port from libserialport's list, a typed device such
// as a simulator's pty, the in-process PumaSimulator, or a simulator on a pty made here),
// the jog pad (+-x +-y +-z and +-yaw +-pitch +-roll, step in mm / degrees, world or tool
// frame), the current W_T_F, path streaming with progress and abort, and a STOP button that
// is always visible and always enabled.
//
// All robot I/O runs in a RobotWorker on its own QThread; the GUI thread only queues
// requests and reads results from signals, so it never waits on the line. Every motion
// is an AlterClient::stream(), so every correction passes the safety envelope
// (seampilot/robot/safety.h); every target is checked against the kinematics (reach,
// joint limits, singularities, joint steps) before anything moves. A GUI heartbeat guards
// the stream: when the GUI thread stalls, the source supplies nothing, and the envelope's
// watchdog stops the robot after K cycles.
//
// Jog rotations: yaw, pitch, roll are rotations about the frame's x, y, z axes (seed 000's
// naming: yaw about x, pitch about y, roll about z), applied as a rotation vector.
#pragma once

#include <QObject>
#include <QPointer>
#include <QThread>
#include <QWidget>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/transform.h"
#include "seampilot/core/weld_path.h"
#include "seampilot/robot/alter_client.h"
#include "seampilot/robot/motion.h"
#include "seampilot/robot/puma_kinematics.h"
#include "seampilot/robot/puma_simulator.h"
#include "seampilot/robot/transport.h"

class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QTimer;

namespace seampilot::gui {

struct RobotConnectionSpec {
  enum class Kind {
    kInProcessSimulator,  // PumaSimulator on an in-memory line, in the worker thread
    kPtySimulator,        // PumaSimulator on a pseudo-terminal in its own thread; the host opens the slave
    kSerialPort,          // a device: libserialport, termios for ptys (e.g. seampilot-puma-sim's)
  };
  Kind kind = Kind::kInProcessSimulator;
  std::string port;                   // kSerialPort
  robot::SerialSettings serial;       // kSerialPort
  bool simulated_time = false;        // kInProcessSimulator: a ManualClock (tests; no waiting)
  robot::SessionOptions session;      // cycle period, ALTER mode, missed-cycle policy, safety limits
  robot::SimulatorOptions simulator;  // the simulators' options (cycle period taken from session)
  robot::PumaConfig config;           // geometry and joint limits for the pre-checks
  [[nodiscard]] std::string describe() const;
};

// What a stream or jog ended with.
struct MotionOutcome {
  bool ok = false;
  bool stopped_early = false;
  QString message;
};

// Lives on the panel's thread; every public slot runs there (queue calls with
// QMetaObject::invokeMethod). abort(), emergencyStop() and heartbeat() are thread-safe.
class RobotWorker : public QObject {
  Q_OBJECT

 public:
  RobotWorker();
  ~RobotWorker() override;

  void connectRobot(const RobotConnectionSpec& spec);
  void disconnectRobot();
  void refreshPose();
  void jog(robot::AlterFrame frame, const robot::Correction& step, const robot::MotionLimits& limits);
  // Streams the poses (flange poses W_T_F) from the current pose.
  void streamPoses(const std::vector<Isometry3>& world_from_flange, const robot::MotionLimits& limits);
  void resetStop();

  // Thread-safe.
  void abort();
  void emergencyStop(const std::string& reason);
  void heartbeat();  // the GUI is alive
  void setHeartbeatTimeout(std::chrono::milliseconds timeout) { heartbeat_timeout_ns_ = timeout.count() * 1000000; }
  [[nodiscard]] bool isBusy() const { return busy_.load(); }

 Q_SIGNALS:
  void connectionChanged(bool connected, const QString& message);
  void poseChanged(const seampilot::Isometry3& world_from_flange);
  void progressChanged(double progress);  // 0..1
  void motionFinished(bool ok, bool stopped_early, const QString& message);
  void busyChanged(bool busy);
  void stopLatched(bool latched, const QString& reason);

 private:
  struct Connection;
  Status checkTargets(const robot::PoseTrajectory& trajectory, const robot::Joints& start, const std::string& what);
  void runStream(robot::PoseTrajectory trajectory);
  void finish(bool ok, bool stopped_early, const QString& message);
  void closeConnection(const QString& message);

  std::unique_ptr<Connection> connection_;
  std::mutex client_mutex_;  // guards connection_'s client pointer for the thread-safe calls
  robot::AlterClient* client_ = nullptr;
  std::atomic<bool> busy_{false};
  std::atomic<std::int64_t> last_heartbeat_ns_{0};
  std::atomic<std::int64_t> heartbeat_timeout_ns_{500000000};
  QTimer* poll_timer_ = nullptr;
};

class RobotPanel : public QWidget {
  Q_OBJECT

 public:
  explicit RobotPanel(QWidget* parent = nullptr);
  ~RobotPanel() override;

  // Connection (asynchronous: connectionChanged() tells the outcome).
  void connectTo(const RobotConnectionSpec& spec);
  void connectSelected();  // what the connection combo box shows
  void disconnectRobot();
  void refreshPorts();
  // What connectSelected() uses besides the port: session (cycle period, ALTER mode,
  // missed-cycle policy, safety limits), simulator options, arm configuration.
  void setConnectionDefaults(const RobotConnectionSpec& defaults) { defaults_ = defaults; }
  [[nodiscard]] const RobotConnectionSpec& connectionDefaults() const { return defaults_; }
  // Reads an arm file (config/robot/puma761.conf, loadPumaConfig) and a safety file
  // (config/robot/safety.conf, loadSafetyLimits) into the defaults; an empty path keeps
  // that part. On an error (it names the file and line) nothing changes. Applies from the
  // next connection.
  Status loadRobotConfiguration(const std::filesystem::path& arm_file, const std::filesystem::path& safety_file);
  [[nodiscard]] bool isConnected() const { return connected_; }
  [[nodiscard]] bool isBusy() const { return busy_; }
  [[nodiscard]] const QString& statusText() const { return status_text_; }

  // Motion (asynchronous: motionFinished() tells the outcome). Refused (false, with a
  // message) when not connected, busy or stopped.
  bool jog(robot::AlterFrame frame, const Eigen::Vector3d& translation_mm, const Eigen::Vector3d& rotation_rad);
  // axis 0..5 = x y z yaw pitch roll, sign +1 / -1, with the pad's step, frame and speed.
  bool jogAxis(int axis, int sign);
  void setJogStep(double millimetres, double degrees);
  void setJogFrame(robot::AlterFrame frame);
  // Streams path `index` of setPaths() (world-frame paths only; point poses are taken as
  // tool poses W_T_T and streamed as W_T_F = W_T_T * flangeFromTool()^-1).
  bool streamPath(int index);
  bool streamPoses(const std::vector<Isometry3>& world_from_flange);
  void abortMotion();    // controlled stop along the path
  void emergencyStop();  // the STOP button: latched until resetStop()
  void resetStop();
  void setMotionLimits(const robot::MotionLimits& path_limits, const robot::MotionLimits& jog_limits);
  void setFlangeFromTool(const Isometry3& flange_from_tool);
  [[nodiscard]] const Isometry3& flangeFromTool() const { return flange_from_tool_; }

  [[nodiscard]] const std::optional<Isometry3>& currentPose() const { return pose_; }
  [[nodiscard]] int progressPercent() const;
  [[nodiscard]] const MotionOutcome& lastOutcome() const { return last_outcome_; }
  [[nodiscard]] bool isStopLatched() const { return stop_latched_; }
  [[nodiscard]] const std::vector<SeamPath>& paths() const { return paths_; }
  // Test hook: stop the GUI heartbeat (as if the GUI thread stalled).
  void setHeartbeatRunning(bool running);

  [[nodiscard]] QPushButton* stopButton() const { return stop_button_; }
  [[nodiscard]] QPushButton* jogButton(int axis, int sign) const;

 public Q_SLOTS:
  void setPaths(const std::vector<seampilot::SeamPath>& paths);

 Q_SIGNALS:
  void poseChanged(const seampilot::Isometry3& world_from_flange);
  void connectionChanged(bool connected, const QString& message);
  void progressChanged(int percent);
  void motionFinished(bool ok, const QString& message);
  void busyChanged(bool busy);

 private:
  void buildUi();
  void updateEnabled();
  void showStatus(const QString& text, bool error = false);
  bool refuseMotion();

  QThread thread_;
  RobotWorker* worker_ = nullptr;  // owned; lives on thread_
  bool connected_ = false;
  bool busy_ = false;
  bool stop_latched_ = false;
  std::optional<Isometry3> pose_;
  double progress_ = 0.0;
  MotionOutcome last_outcome_;
  QString status_text_;
  std::vector<SeamPath> paths_;
  RobotConnectionSpec defaults_;
  Isometry3 flange_from_tool_ = Isometry3::Identity();
  robot::MotionLimits path_limits_;
  robot::MotionLimits jog_limits_;
  robot::AlterFrame jog_frame_ = robot::AlterFrame::kWorld;

  QComboBox* port_combo_ = nullptr;
  QPushButton* connect_button_ = nullptr;
  QPushButton* disconnect_button_ = nullptr;
  QLabel* status_label_ = nullptr;
  QLabel* pose_label_ = nullptr;
  QGroupBox* jog_box_ = nullptr;
  QGroupBox* stream_box_ = nullptr;
  QComboBox* frame_combo_ = nullptr;
  QDoubleSpinBox* step_mm_ = nullptr;
  QDoubleSpinBox* step_deg_ = nullptr;
  QDoubleSpinBox* jog_speed_ = nullptr;
  QPushButton* jog_buttons_[6][2] = {};
  QComboBox* seam_combo_ = nullptr;
  QDoubleSpinBox* path_speed_ = nullptr;
  QPushButton* stream_button_ = nullptr;
  QPushButton* abort_button_ = nullptr;
  QProgressBar* progress_bar_ = nullptr;
  QPushButton* stop_button_ = nullptr;
  QPushButton* reset_button_ = nullptr;
  QTimer* heartbeat_ = nullptr;
};

}  // namespace seampilot::gui
