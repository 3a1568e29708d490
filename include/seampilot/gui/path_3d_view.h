// 3D view of weld paths, drawn with QPainter (orthographic), so it renders under the
// offscreen platform and exports the same picture it shows.
//
// Seams are polylines in their colours; path points are discs coloured by sigma_mm (legend
// at the right); optional tool-frame triads (x red, y green, z blue) per point; the robot's
// flange frame W_T_F with a line from the base; an axes gizmo with labels and a scale bar.
// Mouse: left drag orbits, right or middle drag pans, the wheel zooms, double-click fits,
// a click on a point emits pointClicked(). The points are drawn in their paths' frame
// (SeamPath::frame); the robot pose is drawn in the same space, so it belongs with world
// paths.
#pragma once

#include <QImage>
#include <QPointF>
#include <QString>
#include <QWidget>
#include <optional>
#include <vector>

#include "seampilot/core/transform.h"
#include "seampilot/core/weld_path.h"

namespace seampilot::gui {

class Path3dView : public QWidget {
  Q_OBJECT

 public:
  explicit Path3dView(QWidget* parent = nullptr);

  // Replaces the paths and fits the view to them.
  void setPaths(const std::vector<seampilot::SeamPath>& paths);
  [[nodiscard]] const std::vector<seampilot::SeamPath>& paths() const { return paths_; }
  // Rings the point; seam_id < 0 (or an unknown seam / index) clears the highlight.
  void highlight(int seam_id, int point_index);
  [[nodiscard]] std::optional<std::pair<int, int>> highlighted() const { return highlight_; }
  void setRobotPose(const seampilot::Isometry3& world_from_flange);
  void clearRobotPose();
  [[nodiscard]] const std::optional<seampilot::Isometry3>& robotPose() const { return world_from_flange_; }
  void setToolFramesVisible(bool visible);
  [[nodiscard]] bool toolFramesVisible() const { return tool_frames_; }

  // View: azimuth about the z axis and elevation above the xy plane (degrees, as the UI
  // shows them), scale in pixels per mm, centre the scene point drawn at the middle.
  void setView(double azimuth_deg, double elevation_deg);
  [[nodiscard]] double azimuthDeg() const { return azimuth_deg_; }
  [[nodiscard]] double elevationDeg() const { return elevation_deg_; }
  void setScale(double pixels_per_mm);
  [[nodiscard]] double scale() const { return scale_; }
  void setCentre(const Eigen::Vector3d& centre);
  [[nodiscard]] const Eigen::Vector3d& centre() const { return centre_; }
  // Centre and scale so that the paths (else the robot pose) fill the widget.
  void fitToContent();

  // Widget pixel where a scene point is drawn (for a widget of size()).
  [[nodiscard]] QPointF project(const Eigen::Vector3d& point) const;
  [[nodiscard]] QPointF project(const Eigen::Vector3d& point, const QSize& size) const;
  // The point drawn within `radius_px` of `pixel`, nearest first: (seam id, point index).
  [[nodiscard]] std::optional<std::pair<int, int>> pointAt(const QPointF& pixel, double radius_px = 6.0) const;
  // sigma_mm range of the legend (min, max over all points; 0, 0 without points).
  [[nodiscard]] std::pair<double, double> sigmaRange() const { return {sigma_min_, sigma_max_}; }
  // The colour of a sigma on the legend's scale (blue .. red).
  [[nodiscard]] QColor sigmaColour(double sigma_mm) const;

  // The scene as drawn, at any size.
  [[nodiscard]] QImage render(const QSize& size) const;
  // Writes render(size()) as a PNG through writeFileAtomically (a failure keeps an
  // existing file); false with lastError() set on failure.
  bool exportPng(const QString& file);
  [[nodiscard]] const QString& lastError() const { return last_error_; }

  [[nodiscard]] QSize sizeHint() const override { return {480, 360}; }

 Q_SIGNALS:
  void pointClicked(int seam_id, int point_index);
  void viewChanged();

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 private:
  struct Screen {
    double x, y, depth;  // pixels, and towards the viewer (mm)
  };
  [[nodiscard]] Screen toScreen(const Eigen::Vector3d& point, const QSize& size) const;
  void paintScene(QPainter& painter, const QSize& size) const;
  void paintAxes(QPainter& painter, const QSize& size) const;
  void paintLegend(QPainter& painter, const QSize& size) const;
  void paintRobot(QPainter& painter, const QSize& size) const;
  void updateSigmaRange();

  std::vector<seampilot::SeamPath> paths_;
  std::optional<std::pair<int, int>> highlight_;
  std::optional<seampilot::Isometry3> world_from_flange_;
  bool tool_frames_ = false;
  double azimuth_deg_ = -60.0;
  double elevation_deg_ = 30.0;
  double scale_ = 1.0;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  double extent_mm_ = 100.0;  // the content's size, for triad lengths
  double sigma_min_ = 0.0, sigma_max_ = 0.0;
  QPoint drag_start_;
  QPoint last_mouse_;
  bool dragging_ = false;
  QString last_error_;
};

}  // namespace seampilot::gui
