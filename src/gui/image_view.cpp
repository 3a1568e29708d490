#include "seampilot/gui/image_view.h"

#include <QComboBox>
#include <QDragEnterEvent>
#include <QGraphicsEllipseItem>
#include <QGraphicsPathItem>
#include <QGraphicsPixmapItem>
#include <QGraphicsRectItem>
#include <QGraphicsScene>
#include <QMimeData>
#include <QMouseEvent>
#include <QPainterPath>
#include <QScrollBar>
#include <QUrl>
#include <QWheelEvent>
#include <cmath>

namespace seampilot::gui {
namespace {

QColor qColourOf(const cv::Scalar& bgr, int alpha = 255) {
  return QColor(static_cast<int>(bgr[2]), static_cast<int>(bgr[1]), static_cast<int>(bgr[0]), alpha);
}

QPen cosmeticPen(const QColor& colour, double width) {
  QPen pen(colour, width);
  pen.setCosmetic(true);  // the same on screen at any zoom
  return pen;
}

constexpr int kSideGap = 16;  // px between the left and the other view in Both

}  // namespace

ImageView::ImageView(QWidget* parent) : QGraphicsView(parent) {
  setScene(new QGraphicsScene(this));
  setBackgroundBrush(QColor(48, 48, 48));
  setTransformationAnchor(QGraphicsView::AnchorUnderMouse);
  setResizeAnchor(QGraphicsView::AnchorViewCenter);
  setMouseTracking(true);
  setAcceptDrops(true);
  setFocusPolicy(Qt::StrongFocus);
  image_item_ = scene()->addPixmap(QPixmap());
  image_item_->setTransformationMode(Qt::FastTransformation);  // pixels stay pixels when zoomed
  seam_item_ = scene()->addPixmap(QPixmap());
  highlight_item_ = scene()->addEllipse(QRectF(), cosmeticPen(QColor(255, 0, 255), 2.5));
  highlight_item_->setVisible(false);
  highlight_item_->setZValue(3);
  rubber_band_ = scene()->addRect(QRectF(), cosmeticPen(Qt::cyan, 1.0));
  rubber_band_->setVisible(false);
  preview_item_ = scene()->addPath(QPainterPath(), cosmeticPen(Qt::cyan, 1.5));
  other_image_item_ = scene()->addPixmap(QPixmap());
  other_image_item_->setTransformationMode(Qt::FastTransformation);
  other_seam_item_ = scene()->addPixmap(QPixmap());
  other_seam_item_->setZValue(1);
  side_box_ = new QComboBox(this);
  side_box_->setObjectName(QStringLiteral("viewSide"));
  side_box_->addItem(tr("Left"), static_cast<int>(ViewSide::kLeft));
  side_box_->addItem(tr("Right"), static_cast<int>(ViewSide::kRight));
  side_box_->addItem(tr("Both"), static_cast<int>(ViewSide::kBoth));
  side_box_->setToolTip(
      tr("Show the left (rectified) view, the right one, or both side by side; after Corresponding edges the "
         "right view shows each seam's matched points. Seams are picked on the left view"));
  side_box_->setVisible(false);
  connect(side_box_, &QComboBox::currentIndexChanged, this,
          [this] { setSide(static_cast<ViewSide>(side_box_->currentData().toInt())); });
  layoutSides();
  setToolTip(
      tr("The current step's image. Wheel: zoom; middle button: pan; the Edge picker's tool decides what a "
         "click does"));
}

void ImageView::setImage(const QImage& image) {
  const bool same_size = image.size() == image_.size();
  image_ = image;
  image_item_->setPixmap(QPixmap::fromImage(image));
  layoutSides();
  if (!same_size) fitToWindow();
}

void ImageView::setOtherImage(const QImage& image) {
  const bool had = !other_image_.isNull();
  other_image_ = image;
  other_image_item_->setPixmap(QPixmap::fromImage(image));
  side_box_->setVisible(!image.isNull());
  layoutSides();
  if (had != !image.isNull() && side_ != ViewSide::kLeft) fitToWindow();
}

void ImageView::setSide(ViewSide side) {
  if (side == side_) return;
  side_ = side;
  const int index = side_box_->findData(static_cast<int>(side));
  if (side_box_->currentIndex() != index) side_box_->setCurrentIndex(index);
  layoutSides();
  fitToWindow();
}

bool ImageView::otherImageShown() const {
  return other_image_item_->isVisible();
}

bool ImageView::leftImageShown() const {
  return image_item_->isVisible();
}

QPointF ImageView::sceneOfOther(const QPointF& pixel) const {
  return other_image_item_->pos() + pixel;
}

void ImageView::layoutSides() {
  // Without another image only the left view exists, whatever the box says.
  const bool other = !other_image_.isNull() && side_ != ViewSide::kLeft;
  const bool left = other_image_.isNull() || side_ != ViewSide::kRight;
  image_item_->setVisible(left);
  seam_item_->setVisible(left);
  for (QGraphicsPathItem* item : point_items_) item->setVisible(left);
  if (!left) highlight_item_->setVisible(false);
  other_image_item_->setVisible(other);
  other_seam_item_->setVisible(other);
  for (QGraphicsPathItem* item : other_point_items_) item->setVisible(other);
  const QPointF offset(side_ == ViewSide::kBoth ? image_.width() + kSideGap : 0, 0);
  other_image_item_->setPos(offset);
  other_seam_item_->setPos(offset);
  for (QGraphicsPathItem* item : other_point_items_) item->setPos(offset);
  QRectF rect;
  if (left) rect = QRectF(QPointF(0, 0), QSizeF(image_.size()));
  if (other) rect = rect.united(QRectF(offset, QSizeF(other_image_.size())));
  scene()->setSceneRect(rect);
}

bool ImageView::onLeftImage(const QPoint& pixel) const {
  return image_item_->isVisible() && image_.rect().contains(pixel);
}

void ImageView::resizeEvent(QResizeEvent* event) {
  QGraphicsView::resizeEvent(event);
  side_box_->adjustSize();
  side_box_->move(width() - side_box_->width() - 24, 6);
}

void ImageView::setSeams(const SeamSet& seams, const std::vector<std::vector<cv::Point>>& other_pixels) {
  const cv::Size size = seams.imageSize();
  other_pixels_ = other_pixels;
  if (size.width <= 0 || size.height <= 0) {
    seam_item_->setPixmap(QPixmap());
    other_seam_item_->setPixmap(QPixmap());
    return;
  }
  // The other view: each seam's matched points in its full colour.
  QImage other_overlay(size.width, size.height, QImage::Format_ARGB32);
  other_overlay.fill(Qt::transparent);
  for (std::size_t i = 0; i < seams.seams().size() && i < other_pixels.size(); ++i) {
    const QRgb colour = qColourOf(seams.seams()[i].color).rgba();
    for (const cv::Point& p : other_pixels[i]) {
      if (p.x >= 0 && p.y >= 0 && p.x < size.width && p.y < size.height) other_overlay.setPixel(p.x, p.y, colour);
    }
  }
  other_seam_item_->setPixmap(QPixmap::fromImage(other_overlay));
  QImage overlay(size.width, size.height, QImage::Format_ARGB32);
  overlay.fill(Qt::transparent);
  for (std::size_t i = 0; i < seams.seams().size(); ++i) {
    const Seam& seam = seams.seams()[i];
    const QRgb colour = qColourOf(seam.color).rgba();
    for (const cv::Point& p : seam.pixels) overlay.setPixel(p.x, p.y, colour);
    if (i < other_pixels.size()) {
      const QRgb faded = qColourOf(seam.color, 150).rgba();
      for (const cv::Point& p : other_pixels[i]) {
        if (p.x >= 0 && p.y >= 0 && p.x < size.width && p.y < size.height) overlay.setPixel(p.x, p.y, faded);
      }
    }
  }
  seam_item_->setPixmap(QPixmap::fromImage(overlay));
}

void ImageView::setPaths(const std::vector<SeamPath>& paths) {
  paths_ = paths;
  for (QGraphicsPathItem* item : point_items_) {
    scene()->removeItem(item);
    delete item;
  }
  point_items_.clear();
  for (const SeamPath& path : paths) {
    QPainterPath circles;
    for (const PathPoint& point : path.points) {
      // +0.5: pixel (x, y) covers [x, x+1) in the scene, its centre is at x + 0.5.
      circles.addEllipse(QPointF(point.reference_pixel.x + 0.5, point.reference_pixel.y + 0.5), 1.5, 1.5);
    }
    // The seam's colour, lighter, so the points read as that seam's and stay visible on it.
    const QColor colour = QColor(QString::fromStdString(path.colour)).lighter(170);
    QGraphicsPathItem* item = scene()->addPath(circles, cosmeticPen(colour, 1.0));
    item->setZValue(2);
    point_items_.push_back(item);
  }
  // The other view's points, as on the left: rings in the seam's lighter colour.
  for (QGraphicsPathItem* item : other_point_items_) {
    scene()->removeItem(item);
    delete item;
  }
  other_point_items_.clear();
  for (const SeamPath& path : paths) {
    QPainterPath circles;
    for (const PathPoint& point : path.points)
      circles.addEllipse(QPointF(point.other_pixel.x + 0.5, point.other_pixel.y + 0.5), 1.5, 1.5);
    const QColor colour = QColor(QString::fromStdString(path.colour)).lighter(170);
    QGraphicsPathItem* item = scene()->addPath(circles, cosmeticPen(colour, 1.0));
    item->setZValue(2);
    other_point_items_.push_back(item);
  }
  layoutSides();
  highlight(-1, -1);
}

void ImageView::highlight(int seam_id, int point_index) {
  for (const SeamPath& path : paths_) {
    if (path.seam_id != seam_id || point_index < 0 || point_index >= static_cast<int>(path.points.size())) continue;
    const cv::Point2d& pixel = path.points[static_cast<std::size_t>(point_index)].reference_pixel;
    highlight_item_->setRect(QRectF(pixel.x + 0.5 - 6, pixel.y + 0.5 - 6, 12, 12));
    highlight_item_->setVisible(image_item_->isVisible());
    centerOn(QPointF(pixel.x, pixel.y));
    return;
  }
  highlight_item_->setVisible(false);
}

std::optional<QPointF> ImageView::highlightedPixel() const {
  if (!highlight_item_->isVisible()) return std::nullopt;
  return highlight_item_->rect().center() - QPointF(0.5, 0.5);
}

void ImageView::setTool(PickTool tool) {
  tool_ = tool;
  polyline_.clear();
  updatePolylinePreview(std::nullopt);
  setCursor(tool == PickTool::kPan ? Qt::OpenHandCursor : Qt::CrossCursor);
}

void ImageView::zoomBy(double factor) {
  const double next = zoom() * factor;
  if (next < 0.02 || next > 64) return;
  scale(factor, factor);
}

void ImageView::fitToWindow() {
  if (image_.isNull()) return;
  fitInView(scene()->sceneRect(), Qt::KeepAspectRatio);
}

void ImageView::actualSize() {
  resetTransform();
}

double ImageView::zoom() const {
  return transform().m11();
}

QPoint ImageView::viewportPointOf(const QPointF& pixel) const {
  return mapFromScene(pixel + QPointF(0.5, 0.5));
}

QImage ImageView::neighbourhood(QPoint pixel, int radius) const {
  if (image_.isNull()) return {};
  const QRect area(pixel.x() - radius, pixel.y() - radius, 2 * radius + 1, 2 * radius + 1);
  QImage crop(area.size(), QImage::Format_ARGB32);
  crop.fill(Qt::black);
  const QImage base = image_.convertToFormat(QImage::Format_ARGB32);
  const QImage seams = seam_item_->pixmap().toImage();
  for (int y = 0; y < area.height(); ++y) {
    for (int x = 0; x < area.width(); ++x) {
      const QPoint source = area.topLeft() + QPoint(x, y);
      if (!base.rect().contains(source)) continue;
      QRgb value = base.pixel(source);
      if (seams.rect().contains(source) && qAlpha(seams.pixel(source)) > 0) value = seams.pixel(source);
      crop.setPixel(x, y, value);
    }
  }
  return crop;
}

QPoint ImageView::pixelAt(const QPoint& viewport_point) const {
  const QPointF scene_point = mapToScene(viewport_point);
  return QPoint(static_cast<int>(std::floor(scene_point.x())), static_cast<int>(std::floor(scene_point.y())));
}

void ImageView::wheelEvent(QWheelEvent* event) {
  const double steps = event->angleDelta().y() / 120.0;
  if (steps != 0) zoomBy(std::pow(1.25, steps));
  event->accept();
}

void ImageView::mousePressEvent(QMouseEvent* event) {
  setFocus();
  if (event->button() == Qt::MiddleButton || (event->button() == Qt::LeftButton && tool_ == PickTool::kPan)) {
    panning_ = true;
    pan_last_ = event->pos();
    setCursor(Qt::ClosedHandCursor);
    event->accept();
    return;
  }
  if (event->button() != Qt::LeftButton || image_.isNull()) {
    QGraphicsView::mousePressEvent(event);
    return;
  }
  const QPoint pixel = pixelAt(event->pos());
  // Showing the other view: picks start on the left image only (it is the reference view).
  if (!other_image_.isNull() && side_ != ViewSide::kLeft && !onLeftImage(pixel)) {
    event->accept();
    return;
  }
  pressing_ = true;
  press_pixel_ = pixel;
  if (tool_ == PickTool::kPolyline) {
    polyline_.push_back(pixel);
    updatePolylinePreview(pixel);
  }
  if (tool_ == PickTool::kArc) {
    // Start, a point on the arc, end: a click each; a repeated click does not count.
    if (polyline_.isEmpty() || polyline_.back() != pixel) polyline_.push_back(pixel);
    if (polyline_.size() == 3) {
      const QVector<QPoint> points = polyline_;
      polyline_.clear();
      updateArcPreview(std::nullopt);
      pressing_ = false;
      Q_EMIT arcDrawn(points[0], points[1], points[2]);
    } else {
      updateArcPreview(pixel);
    }
  }
  event->accept();
}

void ImageView::mouseMoveEvent(QMouseEvent* event) {
  if (panning_) {
    const QPoint delta = event->pos() - pan_last_;
    pan_last_ = event->pos();
    horizontalScrollBar()->setValue(horizontalScrollBar()->value() - delta.x());
    verticalScrollBar()->setValue(verticalScrollBar()->value() - delta.y());
    event->accept();
    return;
  }
  const QPoint pixel = pixelAt(event->pos());
  Q_EMIT cursorMoved(pixel, image_.rect().contains(pixel));
  if (pressing_ && (tool_ == PickTool::kArea || tool_ == PickTool::kErase)) updateRubberBand(pixel);
  if (pressing_ && tool_ == PickTool::kLine) {
    QPainterPath line;
    line.moveTo(QPointF(press_pixel_) + QPointF(0.5, 0.5));
    line.lineTo(QPointF(pixel) + QPointF(0.5, 0.5));
    preview_item_->setPath(line);
  }
  if (tool_ == PickTool::kPolyline && !polyline_.isEmpty()) updatePolylinePreview(pixel);
  if (tool_ == PickTool::kArc && !polyline_.isEmpty()) updateArcPreview(pixel);
  QGraphicsView::mouseMoveEvent(event);
}

void ImageView::mouseReleaseEvent(QMouseEvent* event) {
  if (panning_ && (event->button() == Qt::MiddleButton || event->button() == Qt::LeftButton)) {
    panning_ = false;
    setCursor(tool_ == PickTool::kPan ? Qt::OpenHandCursor : Qt::CrossCursor);
    event->accept();
    return;
  }
  if (event->button() != Qt::LeftButton || !pressing_) {
    QGraphicsView::mouseReleaseEvent(event);
    return;
  }
  pressing_ = false;
  const QPoint pixel = pixelAt(event->pos());
  const QRect dragged = QRect(press_pixel_, pixel).normalized();
  rubber_band_->setVisible(false);
  preview_item_->setPath(QPainterPath());
  switch (tool_) {
    case PickTool::kSeed:
      Q_EMIT seedClicked(pixel);
      break;
    case PickTool::kArea:
      if (dragged.width() > 1 && dragged.height() > 1) Q_EMIT areaSelected(dragged);
      break;
    case PickTool::kErase:
      Q_EMIT eraseSelected(dragged);
      break;
    case PickTool::kLine:
      if (pixel != press_pixel_) Q_EMIT lineDrawn(press_pixel_, pixel);
      break;
    case PickTool::kPolyline:
      updatePolylinePreview(pixel);
      break;
    case PickTool::kArc:
      updateArcPreview(polyline_.isEmpty() ? std::nullopt : std::optional<QPoint>(pixel));
      break;
    case PickTool::kPan:
      break;
  }
  event->accept();
}

void ImageView::mouseDoubleClickEvent(QMouseEvent* event) {
  if (tool_ == PickTool::kPolyline && event->button() == Qt::LeftButton) {
    finishPolyline();
    event->accept();
    return;
  }
  if (event->button() == Qt::LeftButton && tool_ == PickTool::kPan) {
    fitToWindow();
    return;
  }
  // Other tools: a double-click is two clicks.
  mousePressEvent(event);
}

void ImageView::keyPressEvent(QKeyEvent* event) {
  if (tool_ == PickTool::kPolyline && (event->key() == Qt::Key_Return || event->key() == Qt::Key_Enter)) {
    finishPolyline();
    return;
  }
  if (event->key() == Qt::Key_Escape) {
    polyline_.clear();
    updatePolylinePreview(std::nullopt);
    rubber_band_->setVisible(false);
    pressing_ = false;
    return;
  }
  QGraphicsView::keyPressEvent(event);
}

void ImageView::finishPolyline() {
  QVector<QPoint> points;
  for (const QPoint& p : polyline_) {
    if (points.isEmpty() || points.back() != p) points.push_back(p);
  }
  polyline_.clear();
  updatePolylinePreview(std::nullopt);
  if (points.size() >= 2) Q_EMIT polylineDrawn(points);
}

void ImageView::updateRubberBand(const QPoint& current) {
  const QRect area = QRect(press_pixel_, current).normalized();
  rubber_band_->setRect(QRectF(area.x(), area.y(), area.width() + 1, area.height() + 1));
  rubber_band_->setPen(cosmeticPen(tool_ == PickTool::kErase ? QColor(255, 80, 80) : QColor(Qt::cyan), 1.0));
  rubber_band_->setVisible(true);
}

void ImageView::updatePolylinePreview(const std::optional<QPoint>& cursor) {
  QPainterPath path;
  for (int i = 0; i < polyline_.size(); ++i) {
    const QPointF p = QPointF(polyline_[i]) + QPointF(0.5, 0.5);
    if (i == 0)
      path.moveTo(p);
    else
      path.lineTo(p);
  }
  if (cursor && !polyline_.isEmpty()) path.lineTo(QPointF(*cursor) + QPointF(0.5, 0.5));
  preview_item_->setPath(path);
}

void ImageView::updateArcPreview(const std::optional<QPoint>& cursor) {
  QVector<QPoint> points = polyline_;
  if (cursor && !points.isEmpty() && points.back() != *cursor) points.push_back(*cursor);
  QPainterPath path;
  const QPointF centre_of_pixel(0.5, 0.5);
  auto lift = [](const QPoint& p) { return Eigen::Vector3d(p.x(), p.y(), 0); };
  auto arc = points.size() == 3 ? circularArcThrough(lift(points[0]), lift(points[1]), lift(points[2]))
                                : Result<CircularArc3>(Status::error("fewer than three points"));
  if (arc) {
    constexpr int kSamples = 96;
    for (int i = 0; i <= kSamples; ++i) {
      const Eigen::Vector3d p = arc->pointAt(arc->sweep * i / kSamples);
      const QPointF q = QPointF(p.x(), p.y()) + centre_of_pixel;
      if (i == 0)
        path.moveTo(q);
      else
        path.lineTo(q);
    }
  } else {
    // One or two points, or three on a line: the segments between them.
    for (int i = 0; i < points.size(); ++i) {
      const QPointF q = QPointF(points[i]) + centre_of_pixel;
      if (i == 0)
        path.moveTo(q);
      else
        path.lineTo(q);
    }
  }
  preview_item_->setPath(path);
}

void ImageView::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void ImageView::dragMoveEvent(QDragMoveEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void ImageView::dropEvent(QDropEvent* event) {
  QStringList files;
  for (const QUrl& url : event->mimeData()->urls()) {
    if (url.isLocalFile()) files << url.toLocalFile();
  }
  if (!files.isEmpty()) {
    Q_EMIT filesDropped(files);
    event->acceptProposedAction();
  }
}

}  // namespace seampilot::gui
