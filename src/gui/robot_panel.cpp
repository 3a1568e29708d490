#include "seampilot/gui/robot_panel.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFont>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QKeySequence>
#include <QLabel>
#include <QMetaObject>
#include <QProgressBar>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>
#include <cmath>
#include <functional>
#include <thread>

#include "seampilot/core/euler.h"
#include "seampilot/robot/realtime.h"
#include "seampilot/robot/safety_config.h"

namespace seampilot::gui {

using namespace seampilot::robot;

namespace {

std::int64_t steadyNanoseconds() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

Joints jointsOf(const StatusMessage& status) {
  Joints q;
  for (int j = 0; j < 6; ++j) q[j] = status.joints[static_cast<std::size_t>(j)];
  return q;
}

QString poseText(const Isometry3& pose) {
  const SeedEuler angles = seedEulerFromRotation(pose.linear());
  auto clean = [](double v) { return std::abs(v) < 5e-5 ? 0.0 : v; };
  return QStringLiteral("x %1  y %2  z %3 mm\nyaw %4  pitch %5  roll %6 °")
      .arg(clean(pose.translation().x()), 0, 'f', 3)
      .arg(clean(pose.translation().y()), 0, 'f', 3)
      .arg(clean(pose.translation().z()), 0, 'f', 3)
      .arg(clean(radToDeg(angles.yaw)), 0, 'f', 3)
      .arg(clean(radToDeg(angles.pitch)), 0, 'f', 3)
      .arg(clean(radToDeg(angles.roll)), 0, 'f', 3);
}

// Supplies the inner source's targets only while the GUI's heartbeat is fresh; otherwise
// nothing, which the safety envelope's watchdog counts (K cycles: stop).
class HeartbeatGuardedSource final : public MotionSource {
 public:
  HeartbeatGuardedSource(MotionSource& inner, std::function<bool()> alive) : inner_(inner), alive_(std::move(alive)) {}
  std::optional<Isometry3> next(const Isometry3& current) override {
    if (!alive_()) return std::nullopt;
    return inner_.next(current);
  }
  [[nodiscard]] bool finished() const override { return inner_.finished(); }
  void requestStop() override { inner_.requestStop(); }
  [[nodiscard]] double progress() const override { return inner_.progress(); }

 private:
  MotionSource& inner_;
  std::function<bool()> alive_;
};

}  // namespace

std::string RobotConnectionSpec::describe() const {
  switch (kind) {
    case Kind::kInProcessSimulator:
      return simulated_time ? "in-process simulator (simulated time)" : "in-process simulator";
    case Kind::kPtySimulator:
      return "simulator on a pseudo-terminal";
    case Kind::kSerialPort:
      return port;
  }
  return port;
}

// ---- RobotWorker ----

struct RobotWorker::Connection {
  RobotConnectionSpec spec;
  SteadyClock steady;
  std::unique_ptr<InProcessRobot> in_process;
  std::unique_ptr<PtyPair> pty;
  std::unique_ptr<PumaSimulator> pty_simulator;
  std::atomic<bool> pty_stop{false};
  std::thread pty_thread;
  std::unique_ptr<Transport> port;
  std::unique_ptr<PumaKinematics> kinematics;
  std::unique_ptr<AlterClient> client;

  ~Connection() {
    client.reset();  // before the line it talks on
    port.reset();
    pty_stop = true;
    if (pty_thread.joinable()) pty_thread.join();
  }
};

RobotWorker::RobotWorker() {
  last_heartbeat_ns_ = steadyNanoseconds();
  poll_timer_ = new QTimer(this);
  poll_timer_->setInterval(500);
  connect(poll_timer_, &QTimer::timeout, this, [this] {
    if (connection_ && !busy_) refreshPose();
  });
}

RobotWorker::~RobotWorker() {
  std::lock_guard lock(client_mutex_);
  client_ = nullptr;
  connection_.reset();
}

void RobotWorker::heartbeat() {
  last_heartbeat_ns_ = steadyNanoseconds();
}

void RobotWorker::connectRobot(const RobotConnectionSpec& spec) {
  if (busy_) {
    Q_EMIT connectionChanged(connection_ != nullptr, tr("busy: a motion is running"));
    return;
  }
  closeConnection(QString());
  auto connection = std::make_unique<Connection>();
  connection->spec = spec;
  connection->kinematics = std::make_unique<PumaKinematics>(spec.config.geometry, spec.config.limits);
  auto fail = [this, &spec](const std::string& message) {
    Q_EMIT connectionChanged(false, QString::fromStdString(spec.describe() + ": " + message));
  };
  if (Status valid = spec.session.check(); !valid) return fail(valid.message());
  SimulatorOptions simulator = spec.simulator;
  simulator.geometry = spec.config.geometry;
  simulator.limits = spec.config.limits;
  simulator.cycle_period = spec.session.cycle_period;
  Transport* transport = nullptr;
  const Clock* clock = &connection->steady;
  switch (spec.kind) {
    case RobotConnectionSpec::Kind::kInProcessSimulator: {
      if (Status valid = simulator.check(); !valid) return fail(valid.message());
      connection->in_process = std::make_unique<InProcessRobot>(simulator, spec.simulated_time);
      transport = &connection->in_process->hostTransport();
      clock = &connection->in_process->clock();
      break;
    }
    case RobotConnectionSpec::Kind::kPtySimulator: {
      if (Status valid = simulator.check(); !valid) return fail(valid.message());
      auto pty = PtyPair::create();
      if (!pty) return fail(pty.message());
      connection->pty = std::move(*pty);
      connection->pty_simulator =
          std::make_unique<PumaSimulator>(connection->pty->master(), connection->steady, simulator);
      Connection* raw = connection.get();
      connection->pty_thread = std::thread([raw] { raw->pty_simulator->run(raw->pty_stop); });
      auto port = openSerialPort(connection->pty->slavePath(), spec.serial);
      if (!port) return fail(port.message());
      connection->port = std::move(*port);
      transport = connection->port.get();
      break;
    }
    case RobotConnectionSpec::Kind::kSerialPort: {
      if (spec.port.empty()) return fail("no serial port given");
      auto port = openSerialPort(spec.port, spec.serial);
      if (!port) return fail(port.message());
      connection->port = std::move(*port);
      transport = connection->port.get();
      break;
    }
  }
  connection->client = std::make_unique<AlterClient>(*transport, *clock, spec.session);
  if (connection->in_process) connection->client->setIdle(connection->in_process->idle());
  if (Status connected = connection->client->connect(); !connected) return fail(connected.message());
  auto status = connection->client->readStatus();
  if (!status) return fail(status.message());
  {
    std::lock_guard lock(client_mutex_);
    connection_ = std::move(connection);
    client_ = connection_->client.get();
  }
  QString message = tr("connected to %1 (controller %2)")
                        .arg(QString::fromStdString(spec.describe()), QString::fromStdString(toString(status->state)));
  if (connection_->pty) message += tr(", pty %1").arg(QString::fromStdString(connection_->pty->slavePath()));
  Q_EMIT connectionChanged(true, message);
  Q_EMIT poseChanged(status->world_from_flange);
  poll_timer_->start();
}

void RobotWorker::closeConnection(const QString& message) {
  poll_timer_->stop();
  if (!connection_) return;
  {
    std::lock_guard lock(client_mutex_);
    client_ = nullptr;
  }
  connection_.reset();
  if (!message.isNull()) Q_EMIT connectionChanged(false, message);
}

void RobotWorker::disconnectRobot() {
  closeConnection(tr("disconnected"));
}

void RobotWorker::refreshPose() {
  if (!connection_) return;
  auto status = connection_->client->readStatus();
  if (!status) {
    if (!connection_->client->isConnected())
      closeConnection(tr("connection lost: %1").arg(QString::fromStdString(status.message())));
    return;
  }
  Q_EMIT poseChanged(status->world_from_flange);
}

void RobotWorker::abort() {
  std::lock_guard lock(client_mutex_);
  if (client_) client_->requestStop();
}

void RobotWorker::emergencyStop(const std::string& reason) {
  std::lock_guard lock(client_mutex_);
  if (client_) client_->envelope().emergencyStop(reason);
}

void RobotWorker::resetStop() {
  if (!connection_) return;
  connection_->client->envelope().reset();
  Q_EMIT stopLatched(false, QString());
}

Status RobotWorker::checkTargets(const PoseTrajectory& trajectory, const Joints& start, const std::string& what) {
  const auto samples = trajectory.sample(connection_->spec.session.cycle_period);
  PathCheckOptions options;
  options.max_joint_step = connection_->spec.simulator.max_joint_step * 0.9;
  const PumaKinematics& kinematics = *connection_->kinematics;
  const auto issues = checkPath(kinematics, samples, kinematics.configurationOf(start), start, options);
  if (issues.empty()) return Status::ok();
  return Status::error(detail::concat(what, ": ", issues.front().message, " (", issues.size(),
                                      " cycle target(s) affected; nothing was sent)"));
}

void RobotWorker::jog(AlterFrame frame, const Correction& step, const MotionLimits& limits) {
  if (!connection_) return finish(false, false, tr("not connected"));
  busy_ = true;
  Q_EMIT busyChanged(true);
  auto status = connection_->client->readStatus();
  if (!status) return finish(false, false, QString::fromStdString(status.message()));
  auto trajectory = jogTrajectory(status->world_from_flange, frame, step, limits);
  if (!trajectory) return finish(false, false, QString::fromStdString(trajectory.message()));
  if (Status ok = checkTargets(*trajectory, jointsOf(*status), "jog"); !ok) {
    return finish(false, false, QString::fromStdString(ok.message()));
  }
  runStream(std::move(*trajectory));
}

void RobotWorker::streamPoses(const std::vector<Isometry3>& world_from_flange, const MotionLimits& limits) {
  if (!connection_) return finish(false, false, tr("not connected"));
  if (world_from_flange.empty()) return finish(false, false, tr("the path has no points"));
  busy_ = true;
  Q_EMIT busyChanged(true);
  auto status = connection_->client->readStatus();
  if (!status) return finish(false, false, QString::fromStdString(status.message()));
  const Joints start = jointsOf(*status);
  const PumaKinematics& kinematics = *connection_->kinematics;
  // Every point by itself first (reach, limits, singularities): nothing moves if one fails.
  const auto issues = checkPath(kinematics, world_from_flange, kinematics.configurationOf(start), start);
  if (!issues.empty()) {
    QString message = tr("%1 point(s) cannot be streamed, nothing was sent:").arg(issues.size());
    for (std::size_t i = 0; i < issues.size() && i < 5; ++i) {
      message += tr("\npoint %1: %2").arg(issues[i].index).arg(QString::fromStdString(issues[i].message));
    }
    return finish(false, false, message);
  }
  std::vector<Isometry3> waypoints = {status->world_from_flange};
  waypoints.insert(waypoints.end(), world_from_flange.begin(), world_from_flange.end());
  auto trajectory = PoseTrajectory::create(waypoints, limits);
  if (!trajectory) return finish(false, false, QString::fromStdString(trajectory.message()));
  if (Status ok = checkTargets(*trajectory, start, "path"); !ok) {
    return finish(false, false, QString::fromStdString(ok.message()));
  }
  runStream(std::move(*trajectory));
}

void RobotWorker::runStream(PoseTrajectory trajectory) {
  AlterClient& client = *connection_->client;
  TrajectoryStreamer streamer(std::move(trajectory), connection_->spec.session.cycle_period);
  HeartbeatGuardedSource source(
      streamer, [this] { return steadyNanoseconds() - last_heartbeat_ns_.load() < heartbeat_timeout_ns_.load(); });
  std::int64_t last_pose_ns = 0;
  int last_percent = -1;
  StreamCallbacks callbacks;
  callbacks.on_cycle = [&](const CycleMessage& cycle, double progress) {
    // A stopped streamer reports 1.0 once finished; the path was not completed.
    const bool aborted = streamer.stopRequested() && streamer.finished();
    const int percent = static_cast<int>(std::floor(progress * 100.0));
    if (!aborted && percent != last_percent) {
      last_percent = percent;
      Q_EMIT progressChanged(progress);
    }
    // Coalesced: the GUI redraws at most every 40 ms.
    const std::int64_t now = steadyNanoseconds();
    if (now - last_pose_ns > 40000000) {
      last_pose_ns = now;
      Q_EMIT poseChanged(cycle.world_from_flange);
    }
  };
  std::optional<Result<StreamReport>> streamed;
  QString scheduling_note;
  {
    // This worker keeps the cycle: real-time priority while streaming, if the system grants it.
    ScopedRealtime scheduling;
    if (!scheduling.granted()) scheduling_note = tr(" (%1)").arg(QString::fromStdString(scheduling.status().message()));
    streamed.emplace(client.stream(source, callbacks));
  }
  auto& report = *streamed;
  if (client.envelope().isStopped()) {
    Q_EMIT stopLatched(true, QString::fromStdString(client.envelope().stopReason()));
  }
  if (!report) {
    const QString message = QString::fromStdString(report.message());
    if (!client.isConnected()) {
      finish(false, false, message);
      closeConnection(tr("connection lost: %1").arg(message));
      return;
    }
    refreshPose();
    return finish(false, false, message);
  }
  Q_EMIT poseChanged(report->final_pose);
  if (!report->stopped_early) Q_EMIT progressChanged(1.0);
  finish(true, report->stopped_early,
         report->stopped_early ? tr("stopped on request after %1 cycles").arg(report->cycles)
                               : tr("done: %1 cycles, controller missed %2, largest step %3 mm")
                                         .arg(report->cycles)
                                         .arg(report->controller_missed)
                                         .arg(report->safety.largest_step, 0, 'f', 3) +
                                     scheduling_note);
}

void RobotWorker::finish(bool ok, bool stopped_early, const QString& message) {
  busy_ = false;
  Q_EMIT motionFinished(ok, stopped_early, message);
  Q_EMIT busyChanged(false);
}

// ---- RobotPanel ----

RobotPanel::RobotPanel(QWidget* parent) : QWidget(parent) {
  jog_limits_.max_speed = 20.0;
  jog_limits_.max_acceleration = 200.0;
  path_limits_.max_speed = 50.0;
  path_limits_.max_acceleration = 500.0;
  buildUi();
  worker_ = new RobotWorker();
  worker_->moveToThread(&thread_);
  connect(&thread_, &QThread::finished, worker_, &QObject::deleteLater);
  connect(worker_, &RobotWorker::connectionChanged, this, [this](bool connected, const QString& message) {
    connected_ = connected;
    if (connected) stop_latched_ = false;
    if (!connected) {
      pose_.reset();
      pose_label_->setText(tr("not connected\n "));
    }
    showStatus(message, !connected && message != tr("disconnected"));
    updateEnabled();
    Q_EMIT connectionChanged(connected, message);
  });
  connect(worker_, &RobotWorker::poseChanged, this, [this](const Isometry3& pose) {
    pose_ = pose;
    pose_label_->setText(poseText(pose));
    Q_EMIT poseChanged(pose);
  });
  connect(worker_, &RobotWorker::progressChanged, this, [this](double progress) {
    progress_ = progress;
    progress_bar_->setValue(progressPercent());
    Q_EMIT progressChanged(progressPercent());
  });
  connect(worker_, &RobotWorker::busyChanged, this, [this](bool busy) {
    busy_ = busy;
    updateEnabled();
    Q_EMIT busyChanged(busy);
  });
  connect(worker_, &RobotWorker::stopLatched, this, [this](bool latched, const QString& reason) {
    stop_latched_ = latched;
    if (latched) showStatus(tr("STOPPED: %1 (press Reset to re-arm)").arg(reason), true);
    updateEnabled();
  });
  connect(worker_, &RobotWorker::motionFinished, this, [this](bool ok, bool stopped_early, const QString& message) {
    last_outcome_ = {ok, stopped_early, message};
    if (!stop_latched_ || ok) showStatus(message, !ok);
    Q_EMIT motionFinished(ok, message);
  });
  thread_.setObjectName(QStringLiteral("robot worker"));
  thread_.start();
  heartbeat_ = new QTimer(this);
  heartbeat_->setInterval(50);
  connect(heartbeat_, &QTimer::timeout, this, [this] { worker_->heartbeat(); });
  heartbeat_->start();
  updateEnabled();
}

RobotPanel::~RobotPanel() {
  // A running stream ends at its next cycle (hold + ALTER_STOP); the worker is deleted on
  // its own thread when the thread finishes, closing the connection.
  worker_->emergencyStop("the robot panel was closed");
  thread_.quit();
  thread_.wait();
}

void RobotPanel::buildUi() {
  auto* layout = new QVBoxLayout(this);

  auto* connection_box = new QGroupBox(tr("Connection"), this);
  auto* connection_layout = new QGridLayout(connection_box);
  port_combo_ = new QComboBox(connection_box);
  port_combo_->setEditable(true);
  port_combo_->setToolTip(
      tr("The controller's ALTER port, a device path (e.g. the /dev/pts/N printed by "
         "seampilot-puma-sim), or a built-in simulator"));
  auto* refresh = new QPushButton(tr("Refresh"), connection_box);
  refresh->setToolTip(tr("List the serial ports again"));
  connect_button_ = new QPushButton(tr("Connect"), connection_box);
  connect_button_->setToolTip(tr("Open the port and start the DDCMP link"));
  disconnect_button_ = new QPushButton(tr("Disconnect"), connection_box);
  disconnect_button_->setToolTip(tr("Close the link (not while a motion runs)"));
  status_label_ = new QLabel(tr("Not connected."), connection_box);
  status_label_->setWordWrap(true);
  status_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  connection_layout->addWidget(port_combo_, 0, 0, 1, 2);
  connection_layout->addWidget(refresh, 0, 2);
  connection_layout->addWidget(connect_button_, 1, 0);
  connection_layout->addWidget(disconnect_button_, 1, 1);
  connection_layout->addWidget(status_label_, 2, 0, 1, 3);
  layout->addWidget(connection_box);
  connect(refresh, &QPushButton::clicked, this, [this] { refreshPorts(); });
  connect(connect_button_, &QPushButton::clicked, this, [this] { connectSelected(); });
  connect(disconnect_button_, &QPushButton::clicked, this, [this] { disconnectRobot(); });
  refreshPorts();

  auto* pose_box = new QGroupBox(tr("Flange W_T_F"), this);
  pose_box->setToolTip(tr("The controller's flange pose (seed 000 angles: R = Rz(roll) Ry(pitch) Rx(yaw))"));
  auto* pose_layout = new QVBoxLayout(pose_box);
  pose_label_ = new QLabel(tr("not connected\n "), pose_box);  // two lines from the start: no relayout
  pose_label_->setFont(QFont(QStringLiteral("monospace")));
  pose_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  pose_layout->addWidget(pose_label_);
  layout->addWidget(pose_box);

  jog_box_ = new QGroupBox(tr("Jog"), this);
  auto* jog_layout = new QGridLayout(jog_box_);
  frame_combo_ = new QComboBox(jog_box_);
  frame_combo_->addItem(tr("world"), 0);
  frame_combo_->addItem(tr("tool"), 1);
  frame_combo_->setToolTip(
      tr("world: translation in world axes, rotation about world axes through the flange; "
         "tool: in the flange's axes"));
  connect(frame_combo_, &QComboBox::currentIndexChanged, this,
          [this](int index) { jog_frame_ = index == 1 ? AlterFrame::kTool : AlterFrame::kWorld; });
  step_mm_ = new QDoubleSpinBox(jog_box_);
  step_mm_->setRange(0.01, 50.0);
  step_mm_->setValue(5.0);
  step_mm_->setSuffix(tr(" mm"));
  step_mm_->setToolTip(tr("Translation step of one jog"));
  step_deg_ = new QDoubleSpinBox(jog_box_);
  step_deg_->setRange(0.01, 30.0);
  step_deg_->setValue(2.0);
  step_deg_->setSuffix(tr(" °"));
  step_deg_->setToolTip(tr("Rotation step of one jog"));
  jog_speed_ = new QDoubleSpinBox(jog_box_);
  jog_speed_->setRange(1.0, 100.0);
  jog_speed_->setValue(jog_limits_.max_speed);
  jog_speed_->setSuffix(tr(" mm/s"));
  jog_speed_->setToolTip(tr("Jog speed"));
  connect(jog_speed_, &QDoubleSpinBox::valueChanged, this, [this](double v) { jog_limits_.max_speed = v; });
  jog_layout->addWidget(new QLabel(tr("frame"), jog_box_), 0, 0);
  jog_layout->addWidget(frame_combo_, 0, 1);
  jog_layout->addWidget(new QLabel(tr("speed"), jog_box_), 0, 2);
  jog_layout->addWidget(jog_speed_, 0, 3);
  jog_layout->addWidget(new QLabel(tr("step"), jog_box_), 1, 0);
  jog_layout->addWidget(step_mm_, 1, 1);
  jog_layout->addWidget(new QLabel(tr("angle"), jog_box_), 1, 2);
  jog_layout->addWidget(step_deg_, 1, 3);
  const char* axes[6] = {"x", "y", "z", "yaw", "pitch", "roll"};
  const char* about[6] = {"along x", "along y", "along z", "about x (yaw)", "about y (pitch)", "about z (roll)"};
  for (int axis = 0; axis < 6; ++axis) {
    for (int s = 0; s < 2; ++s) {
      const int sign = s == 0 ? -1 : 1;
      auto* button = new QPushButton(QStringLiteral("%1%2").arg(sign < 0 ? QStringLiteral("−") : QStringLiteral("+"),
                                                                QString::fromLatin1(axes[axis])),
                                     jog_box_);
      button->setToolTip(
          tr("Jog %1 %2 by one step in the selected frame").arg(sign < 0 ? tr("−") : tr("+"), tr(about[axis])));
      button->setObjectName(
          QStringLiteral("jog_%1_%2")
              .arg(QString::fromLatin1(axes[axis]), sign < 0 ? QStringLiteral("minus") : QStringLiteral("plus")));
      jog_buttons_[axis][s] = button;
      jog_layout->addWidget(button, 2 + axis % 3, (axis / 3) * 2 + s);
      connect(button, &QPushButton::clicked, this, [this, axis, sign] { jogAxis(axis, sign); });
    }
  }
  layout->addWidget(jog_box_);

  stream_box_ = new QGroupBox(tr("Stream path"), this);
  auto* stream_layout = new QGridLayout(stream_box_);
  seam_combo_ = new QComboBox(stream_box_);
  seam_combo_->setToolTip(tr("The seam path to stream (world-frame paths only)"));
  path_speed_ = new QDoubleSpinBox(stream_box_);
  path_speed_->setRange(1.0, 250.0);
  path_speed_->setValue(path_limits_.max_speed);
  path_speed_->setSuffix(tr(" mm/s"));
  path_speed_->setToolTip(tr("Path speed"));
  connect(path_speed_, &QDoubleSpinBox::valueChanged, this, [this](double v) { path_limits_.max_speed = v; });
  stream_button_ = new QPushButton(tr("Stream"), stream_box_);
  stream_button_->setToolTip(tr("Check every point, then stream the path from the current pose"));
  connect(stream_button_, &QPushButton::clicked, this, [this] { streamPath(seam_combo_->currentIndex()); });
  stream_layout->addWidget(seam_combo_, 0, 0);
  stream_layout->addWidget(path_speed_, 0, 1);
  stream_layout->addWidget(stream_button_, 0, 2);
  layout->addWidget(stream_box_);

  auto* motion_layout = new QHBoxLayout();
  progress_bar_ = new QProgressBar(this);
  progress_bar_->setRange(0, 100);
  progress_bar_->setValue(0);
  progress_bar_->setToolTip(tr("Progress of the running motion"));
  abort_button_ = new QPushButton(tr("Abort"), this);
  abort_button_->setToolTip(tr("Decelerate along the path and stop (controlled stop)"));
  connect(abort_button_, &QPushButton::clicked, this, [this] { abortMotion(); });
  motion_layout->addWidget(progress_bar_, 1);
  motion_layout->addWidget(abort_button_);
  layout->addLayout(motion_layout);

  auto* stop_layout = new QHBoxLayout();
  stop_button_ = new QPushButton(tr("STOP"), this);
  stop_button_->setObjectName(QStringLiteral("stopButton"));
  stop_button_->setMinimumHeight(48);
  stop_button_->setStyleSheet(
      QStringLiteral("QPushButton { background: #c62828; color: white; font-weight: bold; font-size: 16pt; }"));
  stop_button_->setToolTip(tr("Emergency stop: the robot holds at the next cycle, ALTER ends; latched until Reset"));
  stop_button_->setShortcut(QKeySequence(Qt::Key_Escape));
  connect(stop_button_, &QPushButton::clicked, this, [this] { emergencyStop(); });
  reset_button_ = new QPushButton(tr("Reset"), this);
  reset_button_->setToolTip(tr("Re-arm after a STOP or a safety stop"));
  connect(reset_button_, &QPushButton::clicked, this, [this] { resetStop(); });
  stop_layout->addWidget(stop_button_, 1);
  stop_layout->addWidget(reset_button_);
  layout->addLayout(stop_layout);
  layout->addStretch(1);
}

void RobotPanel::refreshPorts() {
  const QString current = port_combo_->currentText();
  port_combo_->clear();
  port_combo_->addItem(tr("Simulator (in process)"), QStringLiteral("sim"));
  port_combo_->addItem(tr("Simulator (pseudo-terminal)"), QStringLiteral("pty"));
  auto ports = listSerialPorts();
  if (ports) {
    for (const auto& port : *ports) {
      const QString name = QString::fromStdString(port.name);
      port_combo_->addItem(port.description.empty()
                               ? name
                               : QStringLiteral("%1 (%2)").arg(name, QString::fromStdString(port.description)),
                           name);
    }
  } else {
    port_combo_->setToolTip(
        tr("No serial port list: %1. Type a device path.").arg(QString::fromStdString(ports.message())));
  }
  const int again = port_combo_->findText(current);
  if (again >= 0) port_combo_->setCurrentIndex(again);
}

Status RobotPanel::loadRobotConfiguration(const std::filesystem::path& arm_file,
                                          const std::filesystem::path& safety_file) {
  RobotConnectionSpec next = defaults_;
  if (!arm_file.empty()) {
    auto arm = loadPumaConfig(arm_file);
    if (!arm) return arm.status();
    next.config = *arm;
  }
  if (!safety_file.empty()) {
    auto limits = loadSafetyLimits(safety_file);
    if (!limits) return limits.status();
    next.session.safety = *limits;
  }
  defaults_ = next;
  return Status::ok();
}

void RobotPanel::connectSelected() {
  RobotConnectionSpec spec = defaults_;
  const int index = port_combo_->currentIndex();
  const QString text = port_combo_->currentText().trimmed();
  const QString data = index >= 0 && port_combo_->itemText(index) == port_combo_->currentText()
                           ? port_combo_->itemData(index).toString()
                           : text;
  if (data == QStringLiteral("sim")) {
    spec.kind = RobotConnectionSpec::Kind::kInProcessSimulator;
  } else if (data == QStringLiteral("pty")) {
    spec.kind = RobotConnectionSpec::Kind::kPtySimulator;
  } else {
    spec.kind = RobotConnectionSpec::Kind::kSerialPort;
    spec.port = data.toStdString();
  }
  connectTo(spec);
}

void RobotPanel::connectTo(const RobotConnectionSpec& spec) {
  if (busy_) {
    showStatus(tr("Busy: stop the motion before reconnecting"), true);
    return;
  }
  showStatus(tr("Connecting to %1…").arg(QString::fromStdString(spec.describe())));
  connect_button_->setEnabled(false);
  QMetaObject::invokeMethod(
      worker_, [worker = worker_, spec] { worker->connectRobot(spec); }, Qt::QueuedConnection);
}

void RobotPanel::disconnectRobot() {
  if (busy_) {
    showStatus(tr("Busy: stop the motion before disconnecting"), true);
    return;
  }
  QMetaObject::invokeMethod(
      worker_, [worker = worker_] { worker->disconnectRobot(); }, Qt::QueuedConnection);
}

bool RobotPanel::refuseMotion() {
  QString reason;
  if (!connected_)
    reason = tr("Not connected: connect to a robot or the simulator first");
  else if (busy_)
    reason = tr("Busy: a motion is running");
  else if (stop_latched_)
    reason = tr("STOP is latched: press Reset first");
  if (reason.isEmpty()) return false;
  last_outcome_ = {false, false, reason};
  showStatus(reason, true);
  return true;
}

bool RobotPanel::jog(AlterFrame frame, const Eigen::Vector3d& translation_mm, const Eigen::Vector3d& rotation_rad) {
  if (refuseMotion()) return false;
  Correction step;
  step.translation = translation_mm;
  step.rotation = rotation_rad;
  if (step.isZero()) return false;
  busy_ = true;  // until the worker's busyChanged(false)
  progress_ = 0.0;
  progress_bar_->setValue(0);
  updateEnabled();
  worker_->heartbeat();
  QMetaObject::invokeMethod(
      worker_, [worker = worker_, frame, step, limits = jog_limits_] { worker->jog(frame, step, limits); },
      Qt::QueuedConnection);
  return true;
}

bool RobotPanel::jogAxis(int axis, int sign) {
  if (axis < 0 || axis > 5 || (sign != 1 && sign != -1)) return false;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero(), rotation = Eigen::Vector3d::Zero();
  if (axis < 3) {
    translation[axis] = sign * step_mm_->value();
  } else {
    rotation[axis - 3] = sign * degToRad(step_deg_->value());
  }
  return jog(jog_frame_, translation, rotation);
}

void RobotPanel::setJogStep(double millimetres, double degrees) {
  step_mm_->setValue(millimetres);
  step_deg_->setValue(degrees);
}

void RobotPanel::setJogFrame(AlterFrame frame) {
  frame_combo_->setCurrentIndex(frame == AlterFrame::kTool ? 1 : 0);
  jog_frame_ = frame;
}

void RobotPanel::setPaths(const std::vector<SeamPath>& paths) {
  paths_ = paths;
  seam_combo_->clear();
  for (const auto& path : paths_) {
    seam_combo_->addItem(tr("seam %1 (%2 points, %3 mm, %4)")
                             .arg(path.seam_id)
                             .arg(path.points.size())
                             .arg(path.length_mm, 0, 'f', 1)
                             .arg(QString::fromStdString(path.frame)));
  }
  updateEnabled();
}

bool RobotPanel::streamPath(int index) {
  if (index < 0 || index >= static_cast<int>(paths_.size())) {
    last_outcome_ = {false, false, tr("no path %1 to stream").arg(index)};
    showStatus(last_outcome_.message, true);
    return false;
  }
  const SeamPath& path = paths_[static_cast<std::size_t>(index)];
  if (path.frame != "world") {
    last_outcome_ = {false, false,
                     tr("seam %1 is in the %2 frame: load the hand-eye F_T_C and flange W_T_F so that its path is "
                        "computed in the world frame")
                         .arg(path.seam_id)
                         .arg(QString::fromStdString(path.frame))};
    showStatus(last_outcome_.message, true);
    return false;
  }
  std::vector<Isometry3> poses;
  const Isometry3 tool_from_flange = flange_from_tool_.inverse(Eigen::Isometry);
  for (const auto& point : path.points) {
    poses.push_back(makeIsometry(nearestRotation(point.rotation), point.position) * tool_from_flange);
  }
  return streamPoses(poses);
}

bool RobotPanel::streamPoses(const std::vector<Isometry3>& world_from_flange) {
  if (refuseMotion()) return false;
  busy_ = true;
  progress_ = 0.0;
  progress_bar_->setValue(0);
  updateEnabled();
  worker_->heartbeat();
  QMetaObject::invokeMethod(
      worker_,
      [worker = worker_, world_from_flange, limits = path_limits_] { worker->streamPoses(world_from_flange, limits); },
      Qt::QueuedConnection);
  return true;
}

void RobotPanel::abortMotion() {
  worker_->abort();
}

void RobotPanel::emergencyStop() {
  stop_latched_ = true;
  worker_->emergencyStop("STOP button");
  showStatus(tr("STOPPED by the STOP button (press Reset to re-arm)"), true);
  updateEnabled();
}

void RobotPanel::resetStop() {
  if (busy_) return;
  stop_latched_ = false;
  QMetaObject::invokeMethod(
      worker_, [worker = worker_] { worker->resetStop(); }, Qt::QueuedConnection);
  showStatus(connected_ ? tr("Re-armed") : tr("Not connected."));
  updateEnabled();
}

void RobotPanel::setMotionLimits(const MotionLimits& path_limits, const MotionLimits& jog_limits) {
  path_limits_ = path_limits;
  jog_limits_ = jog_limits;
  path_speed_->setValue(path_limits.max_speed);
  jog_speed_->setValue(jog_limits.max_speed);
}

void RobotPanel::setFlangeFromTool(const Isometry3& flange_from_tool) {
  flange_from_tool_ = flange_from_tool;
}

int RobotPanel::progressPercent() const {
  return static_cast<int>(std::floor(progress_ * 100.0 + 1e-9));
}

void RobotPanel::setHeartbeatRunning(bool running) {
  if (running) {
    worker_->heartbeat();
    heartbeat_->start();
  } else {
    heartbeat_->stop();
  }
}

QPushButton* RobotPanel::jogButton(int axis, int sign) const {
  if (axis < 0 || axis > 5 || (sign != 1 && sign != -1)) return nullptr;
  return jog_buttons_[axis][sign > 0 ? 1 : 0];
}

void RobotPanel::updateEnabled() {
  const bool can_move = connected_ && !busy_ && !stop_latched_;
  QString reason;
  if (!connected_)
    reason = tr("Connect to a robot or the simulator first");
  else if (busy_)
    reason = tr("A motion is running: Abort or STOP it first");
  else if (stop_latched_)
    reason = tr("STOP is latched: press Reset to re-arm");
  jog_box_->setEnabled(can_move);
  jog_box_->setToolTip(can_move ? tr("Jog the flange by one step") : reason);
  stream_box_->setEnabled(can_move && !paths_.empty());
  stream_box_->setToolTip(can_move ? (paths_.empty() ? tr("No path computed yet") : tr("Stream a seam path")) : reason);
  abort_button_->setEnabled(busy_);
  reset_button_->setEnabled(stop_latched_ && !busy_);
  connect_button_->setEnabled(!connected_ && !busy_);
  disconnect_button_->setEnabled(connected_ && !busy_);
  stop_button_->setEnabled(true);  // always
}

void RobotPanel::showStatus(const QString& text, bool error) {
  status_text_ = text;
  status_label_->setText(text);
  status_label_->setStyleSheet(error ? QStringLiteral("color: #b00020;") : QString());
}

}  // namespace seampilot::gui
