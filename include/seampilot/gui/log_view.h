// The Log dock: what ran, how long it took, warnings and errors, newest last, with the time.
#pragma once

#include <QPlainTextEdit>
#include <QString>

namespace seampilot::gui {

class LogView : public QPlainTextEdit {
  Q_OBJECT

 public:
  enum class Level { kInfo, kWarning, kError };
  explicit LogView(QWidget* parent = nullptr);
  void add(Level level, const QString& message);
  [[nodiscard]] QString text() const { return toPlainText(); }
};

}  // namespace seampilot::gui
