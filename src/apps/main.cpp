#include <QApplication>
#include <QStringList>

#include "seampilot/gui/main_window.h"

int main(int argc, char** argv) {
  QApplication application(argc, argv);
  QApplication::setApplicationName(QStringLiteral("SeamPilot"));
  QApplication::setOrganizationName(QStringLiteral("SeamPilot"));
  seampilot::gui::MainWindow window;
  const QStringList arguments = QApplication::arguments();
  if (arguments.size() > 1) window.openImage(arguments.at(1));
  window.show();
  return QApplication::exec();
}
