// Where the images come from (seed 000: "one or two cameras"): a stored stereo pair, a stored
// PSVS complex image, two cameras, one PSVS camera, or one camera moved by the robot between
// two captures (that one needs the PUMA link and is disabled until it lands). Cameras are
// opened through cv::VideoCapture by device index; a missing camera is an error message.
#pragma once

#include <QWidget>
#include <opencv2/core.hpp>

#include "seampilot/core/error.h"

class QComboBox;
class QPushButton;
class QSpinBox;

namespace seampilot::gui {

enum class CaptureSource { kStoredPair, kStoredComplex, kTwoCameras, kPsvsCamera, kMovedCamera };

// One frame from camera `device` (cv::VideoCapture), as 8-bit BGR or grey. Errors name the device.
Result<cv::Mat> captureFrame(int device);

class CaptureSelector : public QWidget {
  Q_OBJECT

 public:
  explicit CaptureSelector(QWidget* parent = nullptr);
  [[nodiscard]] CaptureSource source() const;
  void setSource(CaptureSource source);
  [[nodiscard]] int firstDevice() const;
  [[nodiscard]] int secondDevice() const;
  [[nodiscard]] QComboBox* sourceBox() const { return source_; }
  [[nodiscard]] QPushButton* captureButton() const { return capture_; }

 Q_SIGNALS:
  void sourceChanged(CaptureSource source);
  // Capture pressed (camera sources) or Open pressed (stored sources).
  void captureRequested(CaptureSource source);

 private:
  void refresh();
  QComboBox* source_ = nullptr;
  QSpinBox* first_ = nullptr;
  QSpinBox* second_ = nullptr;
  QPushButton* capture_ = nullptr;
};

}  // namespace seampilot::gui
