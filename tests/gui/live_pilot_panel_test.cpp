// The Live pilot panel end to end (offscreen): a synthesized stereo sequence of a textured
// plate seen from a shaking, approaching rig is written to a temp folder and replayed
// through the panel's worker thread; clicks go through the LiveView as a pilot's would.
#include "seampilot/gui/live_pilot_panel.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <QComboBox>
#include <QDockWidget>
#include <QEventLoop>
#include <QMenu>
#include <QSpinBox>
#include <QTableWidget>
#include <QTcpSocket>
#include <QTimer>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "../../src/gui/cockpit_server.h"
#include "../../src/gui/live_view.h"
#include "core/planar_stereo_sequence.h"
#include "gui_test_support.h"
#include "seampilot/core/atomic_file.h"
#include "seampilot/core/rig_io.h"

namespace seampilot::gui {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

struct Recording {
  StereoRig rig;
  seampilot::test::PlateScene scene;
  std::vector<Isometry3> world_from_left;
  fs::path left, right, rig_dir;
};

Status writeImage(const fs::path& file, const cv::Mat& image) {
  return writeFileAtomically(file, [&](const fs::path& temporary) {
    return cv::imwrite(temporary.string(), image) ? Status::ok() : Status::error("cannot write " + file.string());
  });
}

// 24 frames: a 100 mm approach from 1.05 m towards the plate with a mild shake (the panel's
// default expected distance, 1 m, finds the first stereo match within +-10 px).
const Recording& recording() {
  static const Recording r = [] {
    Recording made;
    made.rig = seampilot::test::idealVergedRig();
    made.scene = seampilot::test::makePlateScene();
    made.world_from_left = seampilot::test::shakingApproach(24, 100.0, 0.3, 1.0);
    const Isometry3 closer = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 150));
    for (Isometry3& pose : made.world_from_left) pose = closer * pose;
    const fs::path root = fs::temp_directory_path() / ("seampilot_live_pilot_" + std::to_string(::getpid()));
    made.left = root / "left";
    made.right = root / "right";
    made.rig_dir = root / "rig";
    fs::create_directories(made.left);
    fs::create_directories(made.right);
    fs::create_directories(made.rig_dir);
    const Status written = writeStereoRig(made.rig_dir, made.rig);
    EXPECT_TRUE(written) << written.message();
    const Isometry3 left_from_right = made.rig.right_from_left.inverse();
    for (std::size_t k = 0; k < made.world_from_left.size(); ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "%06zu.png", k);
      EXPECT_TRUE(writeImage(made.left / name, made.scene.render(made.rig.left, made.world_from_left[k])));
      EXPECT_TRUE(
          writeImage(made.right / name, made.scene.render(made.rig.right, made.world_from_left[k] * left_from_right)));
    }
    std::atexit(
        [] { fs::remove_all(fs::temp_directory_path() / ("seampilot_live_pilot_" + std::to_string(::getpid()))); });
    return made;
  }();
  return r;
}

LivePilotOptions replayOptions(const Recording& r) {
  LivePilotOptions o;
  o.source = LivePilotOptions::Source::kImageSequences;
  o.left = test::qPath(r.left);
  o.right = test::qPath(r.right);
  o.rig_dir = test::qPath(r.rig_dir);
  o.replay_fps = 12;
  // The plate is 0.95-1.05 m away: disparities of 75-95 px on this rig.
  o.bt.max_disparity = 111;
  o.disparity_every = 3;
  return o;
}

// Where an image pixel of the live view is on the widget.
QPoint widgetPoint(const LiveView& view, const cv::Point2d& pixel, const cv::Size& image_size) {
  const QRectF rect = view.imageRect();
  return QPoint(int(std::lround(rect.left() + (pixel.x + 0.5) * rect.width() / image_size.width)),
                int(std::lround(rect.top() + (pixel.y + 0.5) * rect.height() / image_size.height)));
}

const Target* liveTarget(const LivePilotPanel& panel) {
  for (const Target& target : panel.targets()) {
    if (target.state != TargetState::kReleased) return &target;
  }
  return nullptr;
}

// The share of strongly coloured pixels (max - min channel > 40) in a widget rectangle.
double colouredShare(const QImage& image, const QRect& rect) {
  long long coloured = 0, total = 0;
  for (int y = rect.top(); y <= rect.bottom(); ++y) {
    for (int x = rect.left(); x <= rect.right(); ++x) {
      const QColor c = image.pixelColor(x, y);
      coloured += std::max({c.red(), c.green(), c.blue()}) - std::min({c.red(), c.green(), c.blue()}) > 40;
      ++total;
    }
  }
  return total ? double(coloured) / double(total) : 0.0;
}

class LivePilotPanelTest : public test::GuiTest {};

TEST_F(LivePilotPanelTest, ReplayClickTracksWithinTheStereoBoundShowsTheDisparityAndReleasesOnASecondClick) {
  const Recording& r = recording();
  LivePilotPanel panel;
  panel.resize(1400, 820);
  panel.show();
  LivePilotOptions options = replayOptions(r);
  options.record = true;
  // The target ends about 1 m away: with the 1 m default it would be blue, with 0.9 m green.
  options.grasp_distance_mm = 900;
  options.gravity = LivePilotOptions::Gravity::kSimulated;  // the dial and the horizon drawn too
  options.record_dir = test::qPath(seampilot::test::tempDir() / "recorded");
  panel.setOptions(options);
  ASSERT_TRUE(panel.start()) << panel.message().toStdString();
  EXPECT_TRUE(panel.isRunning());
  ASSERT_TRUE(test::waitFor([&] { return panel.framesProcessed() >= 1 && !panel.view()->imageRect().isEmpty(); }))
      << panel.message().toStdString();
  EXPECT_THAT(panel.robotFrame().toStdString(), HasSubstr("left camera frame"));

  // Click textured points until one is accepted (a click may land where too few corners are).
  const cv::Size size(r.rig.left.width, r.rig.left.height);
  const std::vector<cv::Point2d> candidates{{250, 200}, {262, 214}, {240, 226}, {280, 190}};
  for (const cv::Point2d& pixel : candidates) {
    QTest::mouseClick(panel.view(), Qt::LeftButton, Qt::NoModifier, widgetPoint(*panel.view(), pixel, size));
    if (test::waitFor(
            [&] { return liveTarget(panel) != nullptr || panel.message().contains(QStringLiteral("cancelled")); },
            20000) &&
        liveTarget(panel)) {
      break;
    }
  }
  ASSERT_NE(liveTarget(panel), nullptr) << panel.message().toStdString();
  EXPECT_EQ(liveTarget(panel)->id, 1);

  // At the end of the replay the last frame stays: the target is tracked on it.
  ASSERT_TRUE(test::waitFor([&] { return panel.endOfReplay() && panel.disparityFrames() > 0; }, 120000))
      << panel.message().toStdString();
  QTest::qWait(200);  // the GUI timer picks up the last snapshot
  const Target* target = liveTarget(panel);
  ASSERT_NE(target, nullptr);
  ASSERT_EQ(target->state, TargetState::kTracked) << target->note;
  ASSERT_TRUE(target->distance_mm.has_value());
  const Isometry3& last_pose = r.world_from_left.back();
  Eigen::Vector3d under;
  ASSERT_TRUE(r.scene.intersect(r.rig.left, last_pose, target->left, under));
  const double true_distance = (last_pose.inverse() * under).norm();
  ASSERT_GT(target->sigma_mm, 0.0);
  EXPECT_LE(std::abs(*target->distance_mm - true_distance), 3.0 * target->sigma_mm)
      << "distance " << *target->distance_mm << " mm, truth " << true_distance << " mm, sigma " << target->sigma_mm;
  EXPECT_EQ(target->colour, TargetColour::kGreen);  // beyond the 0.9 m grasp distance
  EXPECT_GT(true_distance, 900 + 3 * target->sigma_mm);
  std::printf("live pilot: target 1 at %.1f mm (truth %.1f mm, sigma %.1f mm) after %lld frames\n",
              *target->distance_mm, true_distance, target->sigma_mm, panel.framesProcessed());
  // Camera frame: the robot position is the camera point.
  EXPECT_MATRIX_NEAR(target->robot_point, last_pose.inverse() * under, 3.0 * target->sigma_mm + 1.0);

  // The table shows it.
  QTableWidget* table = panel.targetTable();
  ASSERT_EQ(table->rowCount(), 1);
  EXPECT_EQ(table->item(0, 0)->text(), QStringLiteral("1"));
  EXPECT_EQ(table->item(0, 1)->text(), QStringLiteral("tracked (green)"));
  EXPECT_NEAR(table->item(0, 2)->text().toDouble(), *target->distance_mm, 0.06);
  EXPECT_NEAR(table->item(0, 6)->text().toDouble(), target->sigma_mm, 0.06);

  // The disparity inset is painted at the lower right, and the centre depth is the plate's.
  ASSERT_TRUE(panel.centreDepthMm().has_value());
  Eigen::Vector3d centre_point;
  ASSERT_TRUE(r.scene.intersect(r.rig.left, last_pose, {319.5, 239.5}, centre_point));
  const double true_depth = (last_pose.inverse() * centre_point).z();
  EXPECT_NEAR(*panel.centreDepthMm(), true_depth, 0.03 * true_depth);
  std::printf("live pilot: centre depth %.0f mm (truth %.0f mm)\n", *panel.centreDepthMm(), true_depth);
  const QImage painted = panel.view()->grab().toImage();
  const QRectF image_rect = panel.view()->imageRect();
  const QRect inset(int(image_rect.right() - image_rect.width() / 4 + 4),
                    int(image_rect.bottom() - image_rect.height() / 4 + 4), int(image_rect.width() / 4 - 16),
                    int(image_rect.height() / 4 - 16));
  const QRect opposite(int(image_rect.left() + 10), int(image_rect.top() + image_rect.height() * 0.05),
                       int(image_rect.width() / 4 - 16), int(image_rect.height() / 5));
  EXPECT_GT(colouredShare(painted, inset), 0.5);
  EXPECT_LT(colouredShare(painted, opposite), 0.05);  // the grey plate at the upper left

  if (const QByteArray dir = qgetenv("SEAMPILOT_SCREENSHOT_DIR"); !dir.isEmpty()) {
    panel.grab().save(QString::fromLocal8Bit(dir) + QStringLiteral("/live_pilot.png"));
  }

  // The recorder wrote every pair it saw.
  EXPECT_EQ(panel.framesRecorded(), panel.framesProcessed());
  EXPECT_TRUE(fs::exists(seampilot::test::tempDir() / "recorded/left/000000.png"));
  EXPECT_TRUE(fs::exists(seampilot::test::tempDir() / "recorded/right/000000.png"));

  // A second click on the target releases it.
  QTest::mouseClick(panel.view(), Qt::LeftButton, Qt::NoModifier, widgetPoint(*panel.view(), target->left, size));
  ASSERT_TRUE(test::waitFor([&] { return liveTarget(panel) == nullptr; }, 20000)) << panel.message().toStdString();
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("target 1 released"));

  panel.stop();
  EXPECT_FALSE(panel.isRunning());
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("(stopped)"));
}

TEST_F(LivePilotPanelTest, MissingSequenceMissingCameraAndMissingRigAreMessagesNotCrashes) {
  const Recording& r = recording();
  LivePilotPanel panel;
  panel.resize(900, 600);
  panel.show();

  LivePilotOptions options = replayOptions(r);
  options.left = test::qPath(seampilot::test::tempDir() / "no_such_left");
  options.right = test::qPath(seampilot::test::tempDir() / "no_such_right");
  panel.setOptions(options);
  ASSERT_TRUE(panel.start()) << panel.message().toStdString();
  ASSERT_TRUE(test::waitFor([&] { return panel.message().contains(QStringLiteral("nothing to replay")); }, 20000))
      << panel.message().toStdString();
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("no_such_left"));
  // A click meanwhile is only a message.
  QTest::mouseClick(panel.view(), Qt::LeftButton, Qt::NoModifier, QPoint(450, 300));
  panel.stop();
  EXPECT_FALSE(panel.isRunning());

  // Cameras that are not there: a message and retries every second, until Stop.
  options.source = LivePilotOptions::Source::kTwoCameras;
  options.left = QStringLiteral("/dev/video97");
  options.right = QStringLiteral("/dev/video98");
  panel.setOptions(options);
  ASSERT_TRUE(panel.start());
  ASSERT_TRUE(test::waitFor([&] { return panel.message().contains(QStringLiteral("retrying every second")); }, 20000))
      << panel.message().toStdString();
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("/dev/video97"));
  panel.stop();
  EXPECT_FALSE(panel.isRunning());
  EXPECT_EQ(panel.framesProcessed(), 0);

  // No rig anywhere, a rig folder that is not one, an empty source: refused at start.
  options.source = LivePilotOptions::Source::kImageSequences;
  options.left = test::qPath(r.left);
  options.right = test::qPath(r.right);
  options.rig_dir.clear();
  panel.setOptions(options);
  EXPECT_FALSE(panel.start());
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("Choose a rig folder"));
  options.rig_dir = test::qPath(seampilot::test::tempDir() / "not_a_rig");
  panel.setOptions(options);
  EXPECT_FALSE(panel.start());
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("not_a_rig"));
  options.rig_dir = test::qPath(r.rig_dir);
  options.right.clear();
  panel.setOptions(options);
  EXPECT_FALSE(panel.start());
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("Right source: empty"));
  EXPECT_FALSE(panel.isRunning());
}

TEST_F(LivePilotPanelTest, CockpitStartedFromThePanelStreamsMjpegOnLoopbackAndRefusesOtherInterfacesWithoutToken) {
  const Recording& r = recording();
  LivePilotPanel panel;
  panel.resize(900, 600);
  panel.show();
  LivePilotOptions options = replayOptions(r);
  options.disparity = false;
  panel.setOptions(options);

  ASSERT_TRUE(panel.start());
  ASSERT_TRUE(test::waitFor([&] { return panel.framesProcessed() >= 2; }, 20000)) << panel.message().toStdString();

  // The panel's defaults: 127.0.0.1; port 0 (any free) for the test.
  for (QSpinBox* box : panel.findChildren<QSpinBox*>()) {
    if (box->value() == 8090) box->setValue(0);
  }
  ASSERT_TRUE(panel.startCockpit()) << panel.message().toStdString();
  ASSERT_TRUE(panel.cockpit()->isListening());
  const quint16 port = panel.cockpit()->port();
  EXPECT_EQ(panel.cockpitUrl(), QStringLiteral("http://127.0.0.1:%1/").arg(port));

  QTcpSocket socket;
  socket.connectToHost(QHostAddress::LocalHost, port);
  ASSERT_TRUE(socket.waitForConnected(3000));
  socket.write("GET /stream HTTP/1.1\r\nHost: localhost\r\n\r\n");
  QByteArray received;
  ASSERT_TRUE(test::waitFor(
      [&] {
        received += socket.readAll();
        return received.contains("\r\n\r\n\xff\xd8");  // a part's JPEG start of image
      },
      20000));
  EXPECT_TRUE(received.startsWith("HTTP/1.1 200 OK"));
  EXPECT_TRUE(received.contains("multipart/x-mixed-replace; boundary=seampilotframe"));
  EXPECT_TRUE(received.contains("--seampilotframe\r\nContent-Type: image/jpeg\r\nContent-Length: "));
  // The part decodes to the annotated view (640 x 480).
  const qsizetype begin = received.indexOf("\r\n\r\n\xff\xd8") + 4;
  const qsizetype length_at = received.lastIndexOf("Content-Length: ", begin) + 16;
  const int length = received.mid(length_at, received.indexOf("\r\n", length_at) - length_at).toInt();
  ASSERT_TRUE(test::waitFor(
      [&] {
        received += socket.readAll();
        return received.size() >= begin + length;
      },
      20000));
  const QByteArray jpeg = received.mid(begin, length);
  const cv::Mat decoded = cv::imdecode(std::vector<unsigned char>(jpeg.begin(), jpeg.end()), cv::IMREAD_COLOR);
  EXPECT_EQ(decoded.cols, 640);
  EXPECT_EQ(decoded.rows, 480);
  socket.disconnectFromHost();
  panel.stopCockpit();
  EXPECT_FALSE(panel.cockpit()->isListening());
  EXPECT_TRUE(panel.cockpitUrl().isEmpty());

  // Any interface: a token is required; with one the URL carries it.
  QComboBox* interfaces = nullptr;
  for (QComboBox* box : panel.findChildren<QComboBox*>()) {
    if (box->isEditable()) interfaces = box;
  }
  ASSERT_NE(interfaces, nullptr);
  interfaces->setEditText(QStringLiteral("0.0.0.0"));
  EXPECT_FALSE(panel.startCockpit());
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("needs an access token"));
  EXPECT_FALSE(panel.cockpit()->isListening());
  interfaces->setEditText(QStringLiteral("not-an-address"));
  EXPECT_FALSE(panel.startCockpit());
  EXPECT_THAT(panel.message().toStdString(), HasSubstr("not an IP address"));
  panel.stop();
}

TEST_F(LivePilotPanelTest, MainWindowShowsTheLivePilotDockWithAViewMenuEntry) {
  auto window = makeWindow();
  QDockWidget* dock = window->dock(QStringLiteral("livePilotDock"));
  ASSERT_NE(dock, nullptr);
  EXPECT_EQ(dock->windowTitle(), QStringLiteral("Live pilot"));
  EXPECT_NE(dock->findChild<LivePilotPanel*>(), nullptr);
  EXPECT_NE(window->findChild<LivePilotPanel*>(), nullptr);
  bool in_view_menu = false;
  for (QMenu* menu : window->findChildren<QMenu*>()) {
    if (menu->actions().contains(dock->toggleViewAction())) in_view_menu = true;
  }
  EXPECT_TRUE(in_view_menu);
}

}  // namespace
}  // namespace seampilot::gui
