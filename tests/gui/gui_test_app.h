// One QApplication for all GUI tests of the executable, whichever test runs first.
#pragma once

#include <QApplication>

namespace seampilot::gui::test {

inline QApplication& guiApplication() {
  if (auto* existing = qobject_cast<QApplication*>(QCoreApplication::instance())) return *existing;
  static int argc = 1;
  static char name[] = "gui_tests";
  static char* argv[] = {name, nullptr};
  static QApplication app(argc, argv);
  return app;
}

}  // namespace seampilot::gui::test
