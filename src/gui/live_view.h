// The live pilot view widget (issue 7 §6): the annotated left image (targets, indicators,
// as StereoTracker::drawOverlay() and drawGravityIndicators() draw them) with the colour-mapped
// disparity image inset at the lower right (seed 001 Fig. 10), scaled to fit and letterboxed.
//
// Frames may arrive from any thread at any rate: setFrame()/setDisparity() only store the
// newest image under a mutex; a timer (40 ms by default) repaints when something new
// arrived, so the GUI thread never waits for a camera and redraws are coalesced. A click
// emits imageClicked() in image pixels (for StereoTracker::click()). Another helper owns the
// main window: it only has to add this widget (tab or dock) and connect the signal.
#pragma once

#include <QImage>
#include <QMutex>
#include <QPointF>
#include <QTimer>
#include <QWidget>
#include <atomic>
#include <opencv2/core.hpp>
#include <optional>

namespace seampilot::gui {

class LiveView : public QWidget {
  Q_OBJECT

 public:
  explicit LiveView(QWidget* parent = nullptr);

  // Thread-safe. 8-bit grey or BGR; an empty Mat clears.
  void setFrame(const cv::Mat& annotated);
  void setDisparity(const cv::Mat& colourised);
  void setRepaintInterval(int milliseconds);  // GUI thread; >= 1
  [[nodiscard]] int repaintInterval() const { return timer_.interval(); }

  [[nodiscard]] long long framesReceived() const { return received_; }
  [[nodiscard]] long long framesPainted() const { return painted_; }
  // Where the image sits in the widget (empty before the first frame).
  [[nodiscard]] QRectF imageRect() const;
  // Widget position -> image pixel; none outside the image.
  [[nodiscard]] std::optional<QPointF> imagePixelAt(const QPointF& widget_position) const;

 signals:
  void imageClicked(QPointF image_pixel);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;

 private:
  void refresh();

  QTimer timer_;
  mutable QMutex mutex_;
  QImage pending_frame_, pending_disparity_;
  bool dirty_ = false;
  QImage frame_, disparity_;  // GUI thread only
  std::atomic<long long> received_{0};
  long long painted_ = 0;
};

}  // namespace seampilot::gui
