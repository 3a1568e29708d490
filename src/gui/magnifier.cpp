#include "seampilot/gui/magnifier.h"

#include <QPainter>

namespace seampilot::gui {

Magnifier::Magnifier(QWidget* parent) : QWidget(parent) {
  setMinimumSize(120, 120);
  setToolTip(tr("The pixels around the cursor, enlarged; the cross marks the pixel under the cursor"));
}

void Magnifier::setNeighbourhood(const QImage& neighbourhood) {
  neighbourhood_ = neighbourhood;
  update();
}

void Magnifier::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), QColor(32, 32, 32));
  if (neighbourhood_.isNull()) return;
  const int side = std::min(width(), height());
  const QRect target((width() - side) / 2, (height() - side) / 2, side, side);
  painter.setRenderHint(QPainter::SmoothPixmapTransform, false);
  painter.drawImage(target, neighbourhood_);
  const double cell = static_cast<double>(side) / neighbourhood_.width();
  const QPointF centre = QPointF(target.topLeft()) +
                         QPointF(cell * (neighbourhood_.width() / 2 + 0.5), cell * (neighbourhood_.height() / 2 + 0.5));
  painter.setPen(QPen(QColor(0, 255, 255), 1));
  painter.drawRect(QRectF(centre - QPointF(cell / 2, cell / 2), QSizeF(cell, cell)));
  painter.drawLine(QPointF(target.left(), centre.y()), centre - QPointF(cell, 0));
  painter.drawLine(centre + QPointF(cell, 0), QPointF(target.right(), centre.y()));
  painter.drawLine(QPointF(centre.x(), target.top()), centre - QPointF(0, cell));
  painter.drawLine(centre + QPointF(0, cell), QPointF(centre.x(), target.bottom()));
}

}  // namespace seampilot::gui
