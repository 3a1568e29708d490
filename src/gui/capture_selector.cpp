#include "seampilot/gui/capture_selector.h"

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>
#include <opencv2/videoio.hpp>

namespace seampilot::gui {

Result<cv::Mat> captureFrame(int device) {
  try {
    // V4L2 only: CAP_ANY also tries gphoto2, which scans every USB device (slow, and it
    // leaks the device list under ASan) before a UVC camera is opened.
    cv::VideoCapture camera(device, cv::CAP_V4L2);
    if (!camera.isOpened())
      return Status::error(detail::concat("camera ", device, ": cannot be opened (is it connected?)"));
    cv::Mat frame;
    // The first frames of many cameras are dark or stale: keep the fifth.
    for (int i = 0; i < 5; ++i) {
      if (!camera.read(frame)) return Status::error(detail::concat("camera ", device, ": no frame"));
    }
    if (frame.empty()) return Status::error(detail::concat("camera ", device, ": empty frame"));
    return frame.clone();
  } catch (const cv::Exception& e) {
    return Status::error(detail::concat("camera ", device, ": ", e.what()));
  }
}

CaptureSelector::CaptureSelector(QWidget* parent) : QWidget(parent) {
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(4, 0, 4, 0);
  layout->addWidget(new QLabel(tr("Images:"), this));
  source_ = new QComboBox(this);
  source_->setObjectName(QStringLiteral("captureSource"));
  source_->addItem(tr("Stored pair"), static_cast<int>(CaptureSource::kStoredPair));
  source_->addItem(tr("Stored complex image"), static_cast<int>(CaptureSource::kStoredComplex));
  source_->addItem(tr("Two cameras"), static_cast<int>(CaptureSource::kTwoCameras));
  source_->addItem(tr("One PSVS camera"), static_cast<int>(CaptureSource::kPsvsCamera));
  source_->addItem(tr("One camera moved by the robot"), static_cast<int>(CaptureSource::kMovedCamera));
  source_->setItemData(0, tr("Left and right images from files (two-camera rig)"), Qt::ToolTipRole);
  source_->setItemData(1, tr("A PSVS complex image from a file"), Qt::ToolTipRole);
  source_->setItemData(2, tr("Capture one frame from each of two cameras (device indices)"), Qt::ToolTipRole);
  source_->setItemData(3, tr("Capture a complex image from one PSVS camera"), Qt::ToolTipRole);
  source_->setItemData(4,
                       tr("Capture view 1, jog the robot, capture view 2: the baseline comes from the two flange "
                          "poses and the hand-eye F_T_C (System panel)"),
                       Qt::ToolTipRole);
  source_->setToolTip(tr("Where the images come from"));
  source_->setCurrentIndex(1);
  layout->addWidget(source_);
  first_ = new QSpinBox(this);
  first_->setRange(0, 63);
  first_->setPrefix(tr("cam "));
  first_->setToolTip(tr("Device index of the (left or PSVS) camera"));
  second_ = new QSpinBox(this);
  second_->setRange(0, 63);
  second_->setValue(1);
  second_->setPrefix(tr("cam "));
  second_->setToolTip(tr("Device index of the right camera"));
  layout->addWidget(first_);
  layout->addWidget(second_);
  capture_ = new QPushButton(tr("Open…"), this);
  capture_->setObjectName(QStringLiteral("captureButton"));
  layout->addWidget(capture_);
  connect(source_, &QComboBox::currentIndexChanged, this, [this] {
    refresh();
    Q_EMIT sourceChanged(source());
  });
  connect(capture_, &QPushButton::clicked, this, [this] { Q_EMIT captureRequested(source()); });
  refresh();
}

CaptureSource CaptureSelector::source() const {
  return static_cast<CaptureSource>(source_->currentData().toInt());
}

void CaptureSelector::setSource(CaptureSource source) {
  source_->setCurrentIndex(source_->findData(static_cast<int>(source)));
}

int CaptureSelector::firstDevice() const {
  return first_->value();
}

int CaptureSelector::secondDevice() const {
  return second_->value();
}

void CaptureSelector::setMovedViewsCaptured(int views) {
  moved_views_ = views;
  refresh();
}

void CaptureSelector::refresh() {
  const CaptureSource current = source();
  const bool moved = current == CaptureSource::kMovedCamera;
  const bool camera = moved || current == CaptureSource::kTwoCameras || current == CaptureSource::kPsvsCamera;
  first_->setVisible(camera);
  second_->setVisible(current == CaptureSource::kTwoCameras);
  if (moved) {
    const int next = moved_views_ == 1 ? 2 : 1;
    capture_->setText(tr("Capture view %1").arg(next));
    capture_->setToolTip(next == 1 ? tr("Grab view 1 at the robot's current flange pose; then jog the robot")
                                   : tr("Grab view 2 at the robot's current flange pose and make the pair"));
    return;
  }
  capture_->setText(camera ? tr("Capture") : tr("Open…"));
  capture_->setToolTip(camera ? tr("Grab a frame from the camera(s) and use it as the input")
                              : tr("Choose the image file(s) to use as the input"));
}

}  // namespace seampilot::gui
