// The operator's window: `seampilot [PROJECT.seampilot | IMAGE]`. After a crash the autosaved
// session is offered first.
#include <QApplication>
#include <QStringList>

#include "seampilot/gui/main_window.h"

int main(int argc, char** argv) {
  QApplication application(argc, argv);
  QApplication::setApplicationName(QStringLiteral("SeamPilot"));
  QApplication::setOrganizationName(QStringLiteral("SeamPilot"));
  QApplication::setApplicationVersion(QStringLiteral("0.1.0"));
  seampilot::gui::MainWindow window;
  window.show();
  const QStringList arguments = QApplication::arguments();
  if (window.recoveryAvailable()) {
    window.offerRecovery();
  } else if (arguments.size() > 1) {
    const QString file = arguments.at(1);
    if (file.endsWith(QStringLiteral(".seampilot")))
      window.openProject(file);
    else
      window.openImage(file);
  }
  return QApplication::exec();
}
