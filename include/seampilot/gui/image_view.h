// The central image view: the current step's image with the seams in their colours, the
// corresponding edges, path points as small circles and a highlighted point. Wheel zooms about
// the cursor, fitToWindow() / actualSize() zoom to fit and 1:1, the middle button (or the pan
// tool) pans. The picking tools turn mouse gestures into image-pixel signals:
//   seed: a click; area: a dragged rectangle; line: press-drag-release; polyline: clicks, then
//   a double-click or Enter ends it (Esc cancels); arc: three clicks, its start, a point on it
//   and its end (Esc cancels); erase: a dragged rectangle.
// A two-camera rig also has the other (rectified right) view: the Left / Right / Both box in
// the view's corner shows it alone or beside the left one, with each seam's matched points
// (after the correspondence) and the path points in that view, to check the match. Picking
// stays on the left image: a gesture that starts elsewhere does nothing.
#pragma once

#include <QGraphicsView>
#include <QImage>
#include <QPoint>
#include <QRect>
#include <QVector>
#include <optional>
#include <vector>

#include "seampilot/core/seams.h"
#include "seampilot/core/weld_path.h"

class QGraphicsPixmapItem;
class QGraphicsRectItem;
class QGraphicsPathItem;
class QGraphicsEllipseItem;
class QComboBox;

namespace seampilot::gui {

enum class PickTool { kPan, kSeed, kArea, kLine, kPolyline, kArc, kErase };
enum class ViewSide { kLeft, kRight, kBoth };

class ImageView : public QGraphicsView {
  Q_OBJECT

 public:
  explicit ImageView(QWidget* parent = nullptr);

  // The image shown (8-bit grey or BGR(A) cv::Mat converted by the caller); keeps the zoom
  // when the size is unchanged, fits a new size.
  void setImage(const QImage& image);
  [[nodiscard]] const QImage& image() const { return image_; }
  // Seams drawn over the image; `other_pixels[i]` (may be empty) is seam i's corresponding edge.
  void setSeams(const SeamSet& seams, const std::vector<std::vector<cv::Point>>& other_pixels = {});
  void setPaths(const std::vector<SeamPath>& paths);
  // The other view's image (null: none, as for a PSVS; the Left/Right/Both box is hidden).
  void setOtherImage(const QImage& image);
  [[nodiscard]] const QImage& otherImage() const { return other_image_; }
  void setSide(ViewSide side);
  [[nodiscard]] ViewSide side() const { return side_; }
  [[nodiscard]] bool otherImageShown() const;
  [[nodiscard]] bool leftImageShown() const;
  // The matched other-view pixels drawn there, per seam in setSeams() order.
  [[nodiscard]] const std::vector<std::vector<cv::Point>>& otherSeamPixels() const { return other_pixels_; }
  // Scene position of other-view pixel (x, y)'s top-left corner (shifted right in Both).
  [[nodiscard]] QPointF sceneOfOther(const QPointF& pixel) const;
  [[nodiscard]] QComboBox* sideBox() const { return side_box_; }
  // Rings one path point (seam id, index); seam_id < 0 clears.
  void highlight(int seam_id, int point_index);
  [[nodiscard]] std::optional<QPointF> highlightedPixel() const;

  void setTool(PickTool tool);
  [[nodiscard]] PickTool tool() const { return tool_; }

  void zoomBy(double factor);
  void fitToWindow();
  void actualSize();
  [[nodiscard]] double zoom() const;

  // Viewport position of an image pixel's centre (for tests and the magnifier).
  [[nodiscard]] QPoint viewportPointOf(const QPointF& pixel) const;
  // The image around `pixel` (radius px), for the magnifier.
  [[nodiscard]] QImage neighbourhood(QPoint pixel, int radius) const;

 Q_SIGNALS:
  void seedClicked(QPoint pixel);
  void areaSelected(QRect pixels);
  void lineDrawn(QPoint from, QPoint to);
  void polylineDrawn(QVector<QPoint> points);
  void arcDrawn(QPoint start, QPoint through, QPoint end);
  void eraseSelected(QRect pixels);
  // The cursor over the image (inside = false when it left the image).
  void cursorMoved(QPoint pixel, bool inside);
  void filesDropped(QStringList files);

 protected:
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void keyPressEvent(QKeyEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dragMoveEvent(QDragMoveEvent* event) override;
  void dropEvent(QDropEvent* event) override;

 private:
  [[nodiscard]] QPoint pixelAt(const QPoint& viewport_point) const;
  void updateRubberBand(const QPoint& current);
  void updatePolylinePreview(const std::optional<QPoint>& cursor);
  void finishPolyline();
  void updateArcPreview(const std::optional<QPoint>& cursor);
  void layoutSides();
  [[nodiscard]] bool onLeftImage(const QPoint& pixel) const;

  QImage image_;
  QGraphicsPixmapItem* image_item_ = nullptr;
  QGraphicsPixmapItem* seam_item_ = nullptr;
  std::vector<QGraphicsPathItem*> point_items_;  // one per path, in its colour
  QImage other_image_;
  QGraphicsPixmapItem* other_image_item_ = nullptr;
  QGraphicsPixmapItem* other_seam_item_ = nullptr;
  std::vector<QGraphicsPathItem*> other_point_items_;  // path points in the other view, per path
  std::vector<std::vector<cv::Point>> other_pixels_;
  ViewSide side_ = ViewSide::kLeft;
  QComboBox* side_box_ = nullptr;
  QGraphicsEllipseItem* highlight_item_ = nullptr;
  QGraphicsRectItem* rubber_band_ = nullptr;
  QGraphicsPathItem* preview_item_ = nullptr;
  std::vector<SeamPath> paths_;
  PickTool tool_ = PickTool::kSeed;
  bool pressing_ = false;
  bool panning_ = false;
  QPoint press_pixel_;
  QPoint pan_last_;
  QVector<QPoint> polyline_;
};

}  // namespace seampilot::gui
