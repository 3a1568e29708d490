#include "live_view.h"

#include <QMouseEvent>
#include <QMutexLocker>
#include <QPainter>

#include "seampilot/gui/qt_utils.h"

namespace seampilot::gui {

LiveView::LiveView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(160, 120);
  setAttribute(Qt::WA_OpaquePaintEvent);
  timer_.setInterval(40);
  connect(&timer_, &QTimer::timeout, this, &LiveView::refresh);
  timer_.start();
}

void LiveView::setFrame(const cv::Mat& annotated) {
  const QImage image = annotated.empty() ? QImage() : qImageFromMat(annotated);  // a deep copy, outside the lock
  QMutexLocker lock(&mutex_);
  pending_frame_ = image;
  dirty_ = true;
  ++received_;
}

void LiveView::setDisparity(const cv::Mat& colourised) {
  const QImage image = colourised.empty() ? QImage() : qImageFromMat(colourised);
  QMutexLocker lock(&mutex_);
  pending_disparity_ = image;
  dirty_ = true;
}

void LiveView::setRepaintInterval(int milliseconds) {
  timer_.setInterval(std::max(1, milliseconds));
}

void LiveView::refresh() {
  {
    QMutexLocker lock(&mutex_);
    if (!dirty_) return;
    frame_ = pending_frame_;
    disparity_ = pending_disparity_;
    dirty_ = false;
  }
  update();
}

QRectF LiveView::imageRect() const {
  if (frame_.isNull()) return {};
  const QSizeF size = QSizeF(frame_.size()).scaled(QSizeF(this->size()), Qt::KeepAspectRatio);
  return {QPointF((width() - size.width()) / 2.0, (height() - size.height()) / 2.0), size};
}

std::optional<QPointF> LiveView::imagePixelAt(const QPointF& widget_position) const {
  const QRectF rect = imageRect();
  if (rect.isEmpty() || !rect.contains(widget_position)) return std::nullopt;
  const double scale = frame_.width() / rect.width();
  // Pixel centres at integer coordinates (OpenCV): the image's left edge is x = -0.5.
  return QPointF((widget_position.x() - rect.left()) * scale - 0.5, (widget_position.y() - rect.top()) * scale - 0.5);
}

void LiveView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), Qt::black);
  if (frame_.isNull()) return;
  const QRectF target = imageRect();
  painter.setRenderHint(QPainter::SmoothPixmapTransform);
  painter.drawImage(target, frame_);
  if (!disparity_.isNull()) {
    // The disparity window at the lower right, a quarter of the view's width.
    const QSizeF inset =
        QSizeF(disparity_.size()).scaled(QSizeF(target.width() / 4, target.height() / 4), Qt::KeepAspectRatio);
    const QRectF box(target.right() - inset.width() - 6, target.bottom() - inset.height() - 6, inset.width(),
                     inset.height());
    painter.drawImage(box, disparity_);
    painter.setPen(QPen(Qt::white, 1));
    painter.drawRect(box);
  }
  ++painted_;
}

void LiveView::mousePressEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton) return;
  if (const std::optional<QPointF> pixel = imagePixelAt(event->position())) emit imageClicked(*pixel);
}

}  // namespace seampilot::gui
