#include "seampilot/gui/main_window.h"

#include <QFileDialog>
#include <QLabel>
#include <QPixmap>
#include <QStatusBar>
#include <opencv2/imgcodecs.hpp>

#include "seampilot/gui/qt_utils.h"
#include "ui_main_window.h"

namespace seampilot::gui {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent), ui_(std::make_unique<Ui::MainWindow>()) {
  ui_->setupUi(this);
  connect(ui_->actionOpen, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, tr("Open image"), QString(),
                                                      tr("Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff)"));
    if (!path.isEmpty()) openImage(path);
  });
  connect(ui_->actionQuit, &QAction::triggered, this, &QWidget::close);
}

MainWindow::~MainWindow() = default;

bool MainWindow::openImage(const QString& path) {
  const cv::Mat image = cv::imread(path.toStdString(), cv::IMREAD_UNCHANGED);
  if (image.empty() || image.depth() != CV_8U) {
    statusBar()->showMessage(tr("Cannot read %1 as an 8-bit image").arg(path));
    return false;
  }
  ui_->imageLabel->setPixmap(QPixmap::fromImage(qImageFromMat(image)));
  statusBar()->showMessage(tr("%1: %2 x %3").arg(path).arg(image.cols).arg(image.rows));
  return true;
}

}  // namespace seampilot::gui
