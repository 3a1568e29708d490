// RobotPanel under the offscreen platform, against the in-process PUMA simulator (real
// time, as the GUI runs it) and the pty simulator: connect, jog, stream with progress,
// abort, STOP, the GUI-stall watchdog, refusals.
#include "seampilot/gui/robot_panel.h"

#include <gtest/gtest.h>

#include <QElapsedTimer>
#include <QPushButton>
#include <QSignalSpy>
#include <QTest>
#include <filesystem>
#include <fstream>
#include <functional>

#include "gui_test_support.h"
#include "test_support.h"

namespace seampilot::gui {
namespace {

using namespace seampilot::robot;

bool waitUntil(const std::function<bool()>& done, int timeout_ms) {
  QElapsedTimer timer;
  timer.start();
  while (!done()) {
    if (timer.elapsed() > timeout_ms) return false;
    QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
    QThread::msleep(1);
  }
  return true;
}

RobotConnectionSpec simulatorSpec(RobotConnectionSpec::Kind kind = RobotConnectionSpec::Kind::kInProcessSimulator) {
  RobotConnectionSpec spec;
  spec.kind = kind;
  // A loaded test machine may miss a cycle: the closed loop catches up instead of faulting.
  spec.session.missed = {MissedCycleKind::kZeroIncrement, 3};
  return spec;
}

void connectPanel(RobotPanel& panel, const RobotConnectionSpec& spec = simulatorSpec()) {
  panel.connectTo(spec);
  // The first pose can arrive a cycle after the link is up (a loaded machine, a sanitized build).
  ASSERT_TRUE(waitUntil([&] { return panel.isConnected() && panel.currentPose(); }, 10000))
      << panel.statusText().toStdString();
}

bool waitMotion(RobotPanel& panel, int timeout_ms = 20000) {
  return waitUntil([&] { return !panel.isBusy(); }, timeout_ms);
}

// A straight world-frame seam from the current flange pose along `direction`.
SeamPath straightSeam(const Isometry3& start, const Eigen::Vector3d& direction, double length, int points) {
  SeamPath path;
  path.seam_id = 7;
  path.frame = "world";
  path.length_mm = length;
  for (int i = 1; i <= points; ++i) {
    PathPoint p;
    p.position = start.translation() + direction.normalized() * (length * i / points);
    p.rotation = start.linear();
    path.points.push_back(p);
  }
  return path;
}

TEST(RobotPanel, ControlsAreDisabledUntilConnected) {
  test::application();
  RobotPanel panel;
  panel.show();
  ASSERT_NE(panel.jogButton(0, 1), nullptr);
  EXPECT_FALSE(panel.jogButton(0, 1)->isEnabled());
  EXPECT_FALSE(panel.jogButton(5, -1)->isEnabled());
  EXPECT_TRUE(panel.jogButton(0, 1)->parentWidget()->toolTip().contains(QStringLiteral("Connect")));
  EXPECT_TRUE(panel.stopButton()->isVisible());
  EXPECT_TRUE(panel.stopButton()->isEnabled());
  EXPECT_FALSE(panel.jog(AlterFrame::kWorld, {5, 0, 0}, Eigen::Vector3d::Zero()));
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("Not connected")));
  EXPECT_FALSE(panel.jogAxis(6, 1));
  EXPECT_EQ(panel.jogButton(6, 1), nullptr);
}

TEST(RobotPanel, ConnectsToTheSimulatorAndJogsPlusX5mm) {
  test::application();
  RobotPanel panel;
  panel.show();
  QSignalSpy poses(&panel, &RobotPanel::poseChanged);
  connectPanel(panel);
  EXPECT_TRUE(panel.jogButton(0, 1)->isEnabled());
  const Isometry3 before = *panel.currentPose();
  panel.setJogStep(5.0, 2.0);
  QTest::mouseClick(panel.jogButton(0, 1), Qt::LeftButton);
  EXPECT_TRUE(panel.isBusy());
  EXPECT_FALSE(panel.jogButton(0, 1)->isEnabled());  // no second motion while one runs
  ASSERT_TRUE(waitMotion(panel));
  ASSERT_TRUE(panel.lastOutcome().ok) << panel.lastOutcome().message.toStdString();
  const Isometry3 after = *panel.currentPose();
  EXPECT_MATRIX_NEAR(after.translation() - before.translation(), Eigen::Vector3d(5, 0, 0), 0.01);
  EXPECT_LT(rotationDistance(after.linear(), before.linear()), degToRad(0.001));
  EXPECT_GT(poses.count(), 1);
  // Tool frame: the flange's z axis points down, so +z tool moves the flange down 5 mm.
  panel.setJogFrame(AlterFrame::kTool);
  ASSERT_TRUE(panel.jogAxis(2, 1));
  ASSERT_TRUE(waitMotion(panel));
  ASSERT_TRUE(panel.lastOutcome().ok) << panel.lastOutcome().message.toStdString();
  EXPECT_MATRIX_NEAR(panel.currentPose()->translation() - after.translation(),
                     Eigen::Vector3d(after.linear().col(2) * 5.0), 0.01);
  EXPECT_LT(after.linear()(2, 2), -0.99);
  // A rotation jog: +roll (about world z through the flange) by 2 deg.
  const Isometry3 before_turn = *panel.currentPose();
  panel.setJogFrame(AlterFrame::kWorld);
  ASSERT_TRUE(panel.jogAxis(5, 1));
  ASSERT_TRUE(waitMotion(panel));
  ASSERT_TRUE(panel.lastOutcome().ok) << panel.lastOutcome().message.toStdString();
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(degToRad(2.0), Eigen::Vector3d::UnitZ()) * before_turn.linear();
  EXPECT_LT(rotationDistance(panel.currentPose()->linear(), expected), degToRad(0.001));
  EXPECT_MATRIX_NEAR(panel.currentPose()->translation(), before_turn.translation(), 0.01);
}

TEST(RobotPanel, StreamsASmallPathWithProgressTo100Percent) {
  test::application();
  RobotPanel panel;
  connectPanel(panel);
  const Isometry3 start = *panel.currentPose();
  panel.setPaths({straightSeam(start, {0, 1, 0.2}, 20.0, 5)});
  QSignalSpy progress(&panel, &RobotPanel::progressChanged);
  // The GUI thread only queues the work: the call returns while the motion is still running.
  ASSERT_TRUE(panel.streamPath(0));
  EXPECT_TRUE(panel.isBusy());
  ASSERT_TRUE(waitMotion(panel));
  ASSERT_TRUE(panel.lastOutcome().ok) << panel.lastOutcome().message.toStdString();
  EXPECT_EQ(panel.progressPercent(), 100);
  ASSERT_GT(progress.count(), 5);
  int previous = -1;
  for (const auto& arguments : progress) {
    EXPECT_GE(arguments.at(0).toInt(), previous);
    previous = arguments.at(0).toInt();
  }
  EXPECT_EQ(previous, 100);
  EXPECT_MATRIX_NEAR(panel.currentPose()->translation(), panel.paths()[0].points.back().position, 0.01);
}

TEST(RobotPanel, AbortMidStreamStopsShortOfTheEnd) {
  test::application();
  RobotPanel panel;
  connectPanel(panel);
  const Isometry3 start = *panel.currentPose();
  panel.setPaths({straightSeam(start, {0, -1, 0}, 150.0, 10)});
  ASSERT_TRUE(panel.streamPath(0));
  ASSERT_TRUE(waitUntil([&] { return panel.progressPercent() >= 20; }, 10000));
  panel.abortMotion();
  ASSERT_TRUE(waitMotion(panel));
  EXPECT_TRUE(panel.lastOutcome().ok) << panel.lastOutcome().message.toStdString();
  EXPECT_TRUE(panel.lastOutcome().stopped_early);
  EXPECT_LT(panel.progressPercent(), 100);
  const Eigen::Vector3d stopped_at = panel.currentPose()->translation();
  const double travelled = (stopped_at - start.translation()).norm();
  EXPECT_GT(travelled, 25.0);
  EXPECT_LT(travelled, 100.0);
  // The controlled stop is on the path.
  EXPECT_LT(std::abs(stopped_at.x() - start.translation().x()), 0.01);
  EXPECT_LT(std::abs(stopped_at.z() - start.translation().z()), 0.01);
  // It stays there.
  QTest::qWait(700);
  EXPECT_MATRIX_NEAR(panel.currentPose()->translation(), stopped_at, 1e-3);
  EXPECT_FALSE(panel.isStopLatched());
}

TEST(RobotPanel, StopButtonHaltsAndLatchesUntilReset) {
  test::application();
  RobotPanel panel;
  panel.show();
  connectPanel(panel);
  const Isometry3 start = *panel.currentPose();
  panel.setPaths({straightSeam(start, {0, -1, 0}, 150.0, 10)});
  ASSERT_TRUE(panel.streamPath(0));
  ASSERT_TRUE(waitUntil([&] { return panel.progressPercent() >= 10; }, 10000));
  QTest::mouseClick(panel.stopButton(), Qt::LeftButton);
  EXPECT_TRUE(panel.isStopLatched());
  ASSERT_TRUE(waitMotion(panel));
  EXPECT_FALSE(panel.lastOutcome().ok);
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("emergency stop")))
      << panel.lastOutcome().message.toStdString();
  const double travelled = (panel.currentPose()->translation() - start.translation()).norm();
  EXPECT_LT(travelled, 75.0);
  // Latched: nothing moves until Reset.
  EXPECT_FALSE(panel.jogButton(1, 1)->isEnabled());
  EXPECT_FALSE(panel.jogAxis(1, 1));
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("Reset")));
  panel.resetStop();
  EXPECT_FALSE(panel.isStopLatched());
  const Isometry3 before = *panel.currentPose();
  ASSERT_TRUE(panel.jog(AlterFrame::kWorld, {0, 0, 3}, Eigen::Vector3d::Zero()));
  ASSERT_TRUE(waitMotion(panel));
  ASSERT_TRUE(panel.lastOutcome().ok) << panel.lastOutcome().message.toStdString();
  EXPECT_MATRIX_NEAR(panel.currentPose()->translation() - before.translation(), Eigen::Vector3d(0, 0, 3), 0.01);
}

TEST(RobotPanel, AStalledGuiTripsTheEnvelopeWatchdog) {
  test::application();
  RobotPanel panel;
  connectPanel(panel);
  const Isometry3 start = *panel.currentPose();
  panel.setPaths({straightSeam(start, {0, -1, 0}, 150.0, 10)});
  ASSERT_TRUE(panel.streamPath(0));
  ASSERT_TRUE(waitUntil([&] { return panel.progressPercent() >= 5; }, 10000));
  panel.setHeartbeatRunning(false);  // as if the GUI thread hung
  ASSERT_TRUE(waitMotion(panel));
  EXPECT_FALSE(panel.lastOutcome().ok);
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("watchdog")))
      << panel.lastOutcome().message.toStdString();
  EXPECT_TRUE(panel.isStopLatched());
  EXPECT_LT(panel.progressPercent(), 100);
  panel.setHeartbeatRunning(true);
}

TEST(RobotPanel, UnstreamablePathsAreRefusedAndNothingMoves) {
  test::application();
  RobotPanel panel;
  connectPanel(panel);
  const Isometry3 start = *panel.currentPose();
  SeamPath far = straightSeam(start, {1, 0, 0}, 30.0, 4);
  far.points[2].position = Eigen::Vector3d(3000, 0, 0);  // out of reach
  panel.setPaths({far});
  ASSERT_TRUE(panel.streamPath(0));
  ASSERT_TRUE(waitMotion(panel));
  EXPECT_FALSE(panel.lastOutcome().ok);
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("point 2")))
      << panel.lastOutcome().message.toStdString();
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("nothing was sent")));
  EXPECT_MATRIX_NEAR(panel.currentPose()->translation(), start.translation(), 1e-6);
  // A camera-frame path cannot be streamed at all.
  SeamPath camera = straightSeam(start, {1, 0, 0}, 30.0, 4);
  camera.frame = "camera";
  panel.setPaths({camera});
  EXPECT_FALSE(panel.streamPath(0));
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("camera frame")));
  EXPECT_FALSE(panel.streamPath(3));
}

TEST(RobotPanel, JogsThroughThePtySimulatorAndDisconnects) {
  test::application();
  RobotPanel panel;
  QSignalSpy connection(&panel, &RobotPanel::connectionChanged);
  connectPanel(panel, simulatorSpec(RobotConnectionSpec::Kind::kPtySimulator));
  EXPECT_TRUE(panel.statusText().contains(QStringLiteral("/dev/pts/"))) << panel.statusText().toStdString();
  const Isometry3 before = *panel.currentPose();
  ASSERT_TRUE(panel.jog(AlterFrame::kWorld, {0, 4, 0}, Eigen::Vector3d::Zero()));
  ASSERT_TRUE(waitMotion(panel));
  ASSERT_TRUE(panel.lastOutcome().ok) << panel.lastOutcome().message.toStdString();
  EXPECT_MATRIX_NEAR(panel.currentPose()->translation() - before.translation(), Eigen::Vector3d(0, 4, 0), 0.01);
  panel.disconnectRobot();
  ASSERT_TRUE(waitUntil([&] { return !panel.isConnected(); }, 5000));
  EXPECT_FALSE(panel.jogButton(0, 1)->isEnabled());
  EXPECT_GE(connection.count(), 2);
  // A port that does not exist is a message, not a crash.
  RobotConnectionSpec missing;
  missing.kind = RobotConnectionSpec::Kind::kSerialPort;
  missing.port = "/dev/does-not-exist";
  panel.connectTo(missing);
  ASSERT_TRUE(waitUntil([&] { return connection.count() >= 3; }, 5000));
  EXPECT_FALSE(panel.isConnected());
  EXPECT_TRUE(panel.statusText().contains(QStringLiteral("/dev/does-not-exist"))) << panel.statusText().toStdString();
}

TEST(RobotPanel, ConfigurationFilesReachTheEnvelope) {
  test::application();
  RobotPanel panel;
  // The bundled files are the defaults and connect as they are.
  ASSERT_TRUE(panel.loadRobotConfiguration(seampilot::test::sourceDir() / "config/robot/puma761.conf",
                                           seampilot::test::sourceDir() / "config/robot/safety.conf"));
  EXPECT_DOUBLE_EQ(panel.connectionDefaults().session.safety.max_step, 8.0);
  // A workspace that ends 2 mm in front of the home pose (x 749.264 mm): a 5 mm jog along
  // +x is stopped by the envelope at the boundary.
  const auto safety = seampilot::test::tempDir() / "safety.conf";
  std::ofstream(safety) << "workspace_min -1400 -1400 -900\nworkspace_max 751.3 1400 1500\n";
  ASSERT_TRUE(panel.loadRobotConfiguration({}, safety));
  RobotConnectionSpec defaults = panel.connectionDefaults();
  defaults.session.missed = {MissedCycleKind::kZeroIncrement, 3};
  panel.setConnectionDefaults(defaults);
  panel.connectSelected();  // the first entry: the in-process simulator
  ASSERT_TRUE(waitUntil([&] { return panel.isConnected(); }, 10000)) << panel.statusText().toStdString();
  const Isometry3 start = *panel.currentPose();
  ASSERT_TRUE(panel.jog(AlterFrame::kWorld, {5, 0, 0}, Eigen::Vector3d::Zero()));
  ASSERT_TRUE(waitMotion(panel));
  EXPECT_FALSE(panel.lastOutcome().ok);
  EXPECT_TRUE(panel.lastOutcome().message.contains(QStringLiteral("workspace")))
      << panel.lastOutcome().message.toStdString();
  EXPECT_TRUE(panel.isStopLatched());
  EXPECT_LE(panel.currentPose()->translation().x(), 751.3);
  EXPECT_GT(panel.currentPose()->translation().x(), start.translation().x());
  // A bad file changes nothing and names the file and line.
  const auto bad = seampilot::test::tempDir() / "bad.conf";
  std::ofstream(bad) << "max_step 8\nmax_sped 3\n";
  const Status refused = panel.loadRobotConfiguration({}, bad);
  EXPECT_NE(refused.message().find("bad.conf:2"), std::string::npos) << refused.message();
  EXPECT_DOUBLE_EQ(panel.connectionDefaults().session.safety.workspace.max().x(), 751.3);
}

}  // namespace
}  // namespace seampilot::gui
