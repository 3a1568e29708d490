// The operator's main window. The full dock layout lands with the GUI issue.
#pragma once

#include <QMainWindow>
#include <memory>

namespace Ui {
class MainWindow;
}

namespace seampilot::gui {

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  // Loads an image into the view; returns false (and shows why in the status bar) when
  // the file cannot be read.
  bool openImage(const QString& path);

 private:
  std::unique_ptr<Ui::MainWindow> ui_;
};

}  // namespace seampilot::gui
