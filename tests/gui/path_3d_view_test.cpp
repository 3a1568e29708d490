// Path3dView under the offscreen platform: projection, highlight, PNG export.
#include "seampilot/gui/path_3d_view.h"

#include <gtest/gtest.h>

#include <QFile>
#include <QImage>
#include <QSignalSpy>
#include <QTest>
#include <filesystem>

#include "gui_test_support.h"
#include "test_support.h"

namespace seampilot::gui {
namespace {

using seampilot::test::tempDir;

SeamPath line(int id, const std::string& colour, const Eigen::Vector3d& from, const Eigen::Vector3d& to, int n,
              double sigma_from, double sigma_to) {
  SeamPath path;
  path.seam_id = id;
  path.colour = colour;
  path.frame = "world";
  for (int i = 0; i < n; ++i) {
    const double t = i / double(n - 1);
    PathPoint p;
    p.position = from + t * (to - from);
    p.sigma_mm = sigma_from + t * (sigma_to - sigma_from);
    path.points.push_back(p);
  }
  return path;
}

std::vector<SeamPath> twoSeams() {
  return {line(1, "#ff0000", {700, -50, 0}, {800, -50, 0}, 11, 0.01, 0.05),
          line(2, "#00a000", {700, 50, 0}, {800, 50, 20}, 11, 0.02, 0.10)};
}

TEST(Path3dView, KnownPointsProjectWhereExpected) {
  test::application();
  Path3dView view;
  view.resize(470, 400);  // drawing area 400 x 400 (70 px legend)
  view.setCentre({100, 200, 300});
  view.setScale(2.0);
  // Top view (elevation 90, azimuth 0): x to the right, y up the screen.
  view.setView(0, 90);
  const QPointF middle = view.project({100, 200, 300});
  EXPECT_NEAR(middle.x(), 200.0, 1e-9);
  EXPECT_NEAR(middle.y(), 200.0, 1e-9);
  QPointF p = view.project({110, 200, 300});
  EXPECT_NEAR(p.x(), 220.0, 1e-9);
  EXPECT_NEAR(p.y(), 200.0, 1e-9);
  p = view.project({100, 210, 300});
  EXPECT_NEAR(p.x(), 200.0, 1e-9);
  EXPECT_NEAR(p.y(), 180.0, 1e-9);
  // Front view (elevation 0): z up the screen, y along the line of sight.
  view.setView(0, 0);
  p = view.project({100, 200, 310});
  EXPECT_NEAR(p.x(), 200.0, 1e-9);
  EXPECT_NEAR(p.y(), 180.0, 1e-9);
  p = view.project({100, 260, 300});
  EXPECT_NEAR(p.x(), 200.0, 1e-9);
  EXPECT_NEAR(p.y(), 200.0, 1e-9);
  // Azimuth 90 turns the scene: +y now points to the right.
  view.setView(90, 0);
  p = view.project({100, 215, 300});
  EXPECT_NEAR(p.x(), 230.0, 1e-9);
  EXPECT_NEAR(p.y(), 200.0, 1e-9);
  // An isometric-ish view keeps distances along the screen axes scaled by the zoom.
  view.setView(-60, 30);
  const QPointF a = view.project({0, 0, 0}), b = view.project({0, 0, 50});
  EXPECT_NEAR(std::hypot(b.x() - a.x(), b.y() - a.y()), 2.0 * 50 * std::cos(30 * 3.14159265358979 / 180), 1e-9);
}

TEST(Path3dView, FitPutsEveryPointInsideTheDrawingArea) {
  test::application();
  Path3dView view;
  view.resize(470, 400);
  view.setPaths(twoSeams());
  for (const auto& path : view.paths()) {
    for (const auto& point : path.points) {
      const QPointF q = view.project(point.position);
      EXPECT_GT(q.x(), 0);
      EXPECT_LT(q.x(), 400);
      EXPECT_GT(q.y(), 0);
      EXPECT_LT(q.y(), 400);
    }
  }
  EXPECT_DOUBLE_EQ(view.sigmaRange().first, 0.01);
  EXPECT_DOUBLE_EQ(view.sigmaRange().second, 0.10);
  EXPECT_NE(view.sigmaColour(0.01), view.sigmaColour(0.10));
}

TEST(Path3dView, HighlightChangesThePixelsAroundThePoint) {
  test::application();
  Path3dView view;
  view.resize(470, 400);
  view.setPaths(twoSeams());
  const QImage before = view.render(view.size());
  view.highlight(2, 5);
  ASSERT_TRUE(view.highlighted());
  const QImage after = view.render(view.size());
  const QPointF centre = view.project(view.paths()[1].points[5].position);
  int changed_near = 0, changed_far = 0;
  for (int y = 0; y < after.height(); ++y) {
    for (int x = 0; x < after.width(); ++x) {
      if (before.pixel(x, y) == after.pixel(x, y)) continue;
      // The ring: radius 9, pen 4 (outer edge 11) plus a pixel of antialiasing.
      (std::hypot(x - centre.x(), y - centre.y()) <= 12.5 ? changed_near : changed_far)++;
    }
  }
  EXPECT_GT(changed_near, 30);
  EXPECT_EQ(changed_far, 0);
  // Unknown seam or index clears it.
  view.highlight(2, 99);
  EXPECT_FALSE(view.highlighted());
  EXPECT_EQ(view.render(view.size()), before);
}

TEST(Path3dView, ExportWritesAValidPngAtomically) {
  test::application();
  Path3dView view;
  view.resize(320, 240);
  view.setPaths(twoSeams());
  view.setRobotPose(makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(750, 0, 100)));
  const auto file = tempDir() / "view.png";
  ASSERT_TRUE(view.exportPng(QString::fromStdString(file.string()))) << view.lastError().toStdString();
  QImage read(QString::fromStdString(file.string()));
  ASSERT_FALSE(read.isNull());
  EXPECT_EQ(read.size(), QSize(320, 240));
  EXPECT_EQ(read.convertToFormat(QImage::Format_ARGB32),
            view.render(view.size()).convertToFormat(QImage::Format_ARGB32));
  // No temporary left next to it.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(tempDir())) files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
  // An unwritable folder is an error naming the file; nothing is created.
  const QString bad = QString::fromStdString((tempDir() / "missing" / "view.png").string());
  EXPECT_FALSE(view.exportPng(bad));
  EXPECT_TRUE(view.lastError().contains(QStringLiteral("view.png")));
  EXPECT_FALSE(QFile::exists(bad));
}

TEST(Path3dView, RobotPoseIsDrawn) {
  test::application();
  Path3dView view;
  view.resize(470, 400);
  view.setPaths(twoSeams());
  const QImage without = view.render(view.size());
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  view.setRobotPose(makeIsometry(down, Eigen::Vector3d(750, 0, 60)));
  const QImage with = view.render(view.size());
  const QPointF flange = view.project({750, 0, 60});
  // The flange's z axis (pointing down) is drawn in blue just below the origin on screen.
  bool blue_found = false;
  for (int dy = 2; dy < 20 && !blue_found; ++dy) {
    const QColor c = with.pixelColor(int(flange.x()), int(flange.y()) + dy);
    blue_found = c.blue() > 150 && c.red() < 120 && c.green() < 150;
  }
  EXPECT_TRUE(blue_found);
  EXPECT_NE(with, without);
  view.clearRobotPose();
  EXPECT_EQ(view.render(view.size()), without);
}

TEST(Path3dView, ToolFrameTriadsAreDrawnWhenEnabled) {
  test::application();
  Path3dView view;
  view.resize(470, 400);
  auto seams = twoSeams();
  // Point frames: x along the seam, z down (the torch), y = z x x.
  for (auto& path : seams) {
    for (auto& point : path.points) point.rotation << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  }
  view.setPaths(seams);
  const QImage plain = view.render(view.size());
  EXPECT_FALSE(view.toolFramesVisible());
  view.setToolFramesVisible(true);
  const QImage triads = view.render(view.size());
  EXPECT_NE(plain, triads);
  // The z triad of a point points down the screen (blue just below the point).
  const QPointF point = view.project(view.paths()[0].points[5].position);
  bool blue = false;
  for (int dy = 5; dy < 12 && !blue; ++dy) {
    const QColor c = triads.pixelColor(int(std::lround(point.x())), int(point.y()) + dy);
    blue = c.blue() > 150 && c.red() < 150;
  }
  EXPECT_TRUE(blue);
}

TEST(Path3dView, DragOrbitsWheelZoomsClickPicks) {
  test::application();
  Path3dView view;
  view.resize(470, 400);
  view.show();
  view.setPaths(twoSeams());
  const double azimuth = view.azimuthDeg(), scale = view.scale();
  QTest::mousePress(&view, Qt::LeftButton, {}, QPoint(100, 100));
  QTest::mouseMove(&view, QPoint(140, 110));
  QMouseEvent move(QEvent::MouseMove, QPointF(160, 120), view.mapToGlobal(QPointF(160, 120)), Qt::NoButton,
                   Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(&view, &move);
  QTest::mouseRelease(&view, Qt::LeftButton, {}, QPoint(160, 120));
  EXPECT_NE(view.azimuthDeg(), azimuth);
  QWheelEvent wheel(QPointF(200, 200), view.mapToGlobal(QPointF(200, 200)), QPoint(), QPoint(0, 120), Qt::NoButton,
                    Qt::NoModifier, Qt::NoScrollPhase, false);
  QApplication::sendEvent(&view, &wheel);
  EXPECT_NEAR(view.scale(), scale * 1.15, 1e-9);
  QSignalSpy clicked(&view, &Path3dView::pointClicked);
  const QPoint target = view.project(view.paths()[0].points[3].position).toPoint();
  QTest::mouseClick(&view, Qt::LeftButton, {}, target);
  ASSERT_EQ(clicked.count(), 1);
  EXPECT_EQ(clicked.at(0).at(0).toInt(), 1);
  EXPECT_EQ(clicked.at(0).at(1).toInt(), 3);
  EXPECT_EQ(view.highlighted(), std::make_pair(1, 3));
}

}  // namespace
}  // namespace seampilot::gui
