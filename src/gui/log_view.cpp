#include "seampilot/gui/log_view.h"

#include <QTime>

namespace seampilot::gui {

LogView::LogView(QWidget* parent) : QPlainTextEdit(parent) {
  setReadOnly(true);
  setMaximumBlockCount(5000);
  setObjectName(QStringLiteral("log"));
  setToolTip(tr("What ran, how long it took, warnings and errors"));
}

void LogView::add(Level level, const QString& message) {
  const QString prefix = level == Level::kError     ? tr("error: ")
                         : level == Level::kWarning ? tr("warning: ")
                                                    : QString();
  appendPlainText(
      QStringLiteral("%1  %2%3").arg(QTime::currentTime().toString(QStringLiteral("HH:mm:ss")), prefix, message));
}

}  // namespace seampilot::gui
