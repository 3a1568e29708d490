// Where the images come from (seed 000: "one or two cameras"): a stored stereo pair, a stored
// PSVS complex image, two cameras, one PSVS camera, or one camera moved by the robot between
// two captures (view 1 at one flange pose, jog, view 2 at another: the main window reads the
// robot's pose back at each capture). Cameras are opened through cv::VideoCapture by device
// index; a missing camera is an error message.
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
  // Moved camera: how many views of the current pair are captured (0, 1; 2 = a pair is done,
  // the next capture starts a new one). The button reads "Capture view 1" or "Capture view 2".
  void setMovedViewsCaptured(int views);
  [[nodiscard]] int movedViewsCaptured() const { return moved_views_; }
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
  int moved_views_ = 0;
};

}  // namespace seampilot::gui
