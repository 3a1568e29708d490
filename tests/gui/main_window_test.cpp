// Smoke test of the (still minimal) main window under the offscreen platform.
#include "seampilot/gui/main_window.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QLabel>
#include <QStatusBar>

#include "test_support.h"

namespace seampilot::gui {
namespace {

QApplication& application() {
  static int argc = 1;
  static char name[] = "gui_tests";
  static char* argv[] = {name, nullptr};
  static QApplication app(argc, argv);
  return app;
}

TEST(MainWindow, OpensTheBundledSample) {
  application();
  MainWindow window;
  window.show();
  const QString sample = QString::fromStdString((test::sourceDir() / "resources/samples/psvs/complex.png").string());
  EXPECT_TRUE(window.openImage(sample));
  EXPECT_TRUE(window.statusBar()->currentMessage().contains(QStringLiteral("512 x 512")));
  const QImage shot = window.grab().toImage();
  EXPECT_FALSE(shot.isNull());
}

TEST(MainWindow, AnUnreadableFileIsAMessageNotACrash) {
  application();
  MainWindow window;
  EXPECT_FALSE(window.openImage(QStringLiteral("/nonexistent/image.png")));
  EXPECT_TRUE(window.statusBar()->currentMessage().contains(QStringLiteral("Cannot read")));
}

}  // namespace
}  // namespace seampilot::gui
