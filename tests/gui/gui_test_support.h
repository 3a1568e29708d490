// Shared by the GUI tests (offscreen platform): one QApplication, isolated settings and
// recovery files per test, waiting for the main window's background work.
#pragma once

#include <gtest/gtest.h>

#include <QApplication>
#include <QElapsedTimer>
#include <QSettings>
#include <QStandardPaths>
#include <QTest>
#include <filesystem>
#include <functional>

#include "seampilot/gui/main_window.h"
#include "test_support.h"

namespace seampilot::gui::test {

inline QApplication& application() {
  static int argc = 1;
  static char name[] = "gui_tests";
  static char* argv[] = {name, nullptr};
  static QApplication* app = [] {
    qputenv("QT_QPA_PLATFORM", "offscreen");
    QStandardPaths::setTestModeEnabled(true);  // settings and app data under ~/.qttest
    auto* created = new QApplication(argc, argv);
    QApplication::setOrganizationName(QStringLiteral("SeamPilotTests"));
    QApplication::setApplicationName(QStringLiteral("gui_tests"));
    return created;
  }();
  return *app;
}

inline QString qPath(const std::filesystem::path& path) {
  return QString::fromStdString(path.string());
}

inline std::filesystem::path samplesDir() {
  return seampilot::test::sourceDir() / "resources/samples";
}

// Processes events until `done` or the timeout; true when done.
inline bool waitFor(const std::function<bool()>& done, int timeout_ms = 60000) {
  QElapsedTimer timer;
  timer.start();
  while (!done()) {
    if (timer.elapsed() > timeout_ms) return false;
    QTest::qWait(5);
  }
  return true;
}

inline bool waitIdle(const MainWindow& window, int timeout_ms = 60000) {
  return waitFor([&] { return !window.isBusy(); }, timeout_ms);
}

// A window with its own settings and recovery file, shown at a fixed size.
class GuiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    application();
    // Settings of this test only (ctest runs tests in parallel processes).
    const QString settings = QString::fromStdString((seampilot::test::tempDir() / "settings").string());
    QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settings);
    QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, settings);
    QSettings().clear();
  }
  std::unique_ptr<MainWindow> makeWindow() {
    auto window = std::make_unique<MainWindow>();
    window->setRecoveryFile(qPath(seampilot::test::tempDir() / "recovery.seampilot"));
    window->resize(1500, 950);
    window->show();
    return window;
  }
};

}  // namespace seampilot::gui::test
