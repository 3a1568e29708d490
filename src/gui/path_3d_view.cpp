#include "seampilot/gui/path_3d_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <limits>

#include "seampilot/core/atomic_file.h"

namespace seampilot::gui {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kLegendWidth = 70;  // right margin kept for the sigma legend

QColor seamColour(const std::string& colour) {
  const QColor parsed(QString::fromStdString(colour));
  return parsed.isValid() ? parsed : QColor(Qt::red);
}

// A "nice" scale-bar length (1, 2 or 5 times a power of ten) close to `target_mm`.
double niceLength(double target_mm) {
  const double power = std::pow(10.0, std::floor(std::log10(std::max(target_mm, 1e-6))));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * power <= target_mm) return m * power;
  }
  return power;
}

}  // namespace

Path3dView::Path3dView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(false);
  setFocusPolicy(Qt::WheelFocus);
  setMinimumSize(160, 120);
  setToolTip(tr("3D path: drag to orbit, right-drag to pan, wheel to zoom, double-click to fit"));
}

void Path3dView::setPaths(const std::vector<SeamPath>& paths) {
  paths_ = paths;
  highlight_.reset();
  updateSigmaRange();
  fitToContent();
}

void Path3dView::updateSigmaRange() {
  sigma_min_ = std::numeric_limits<double>::infinity();
  sigma_max_ = -std::numeric_limits<double>::infinity();
  for (const auto& path : paths_) {
    for (const auto& point : path.points) {
      if (!std::isfinite(point.sigma_mm)) continue;
      sigma_min_ = std::min(sigma_min_, point.sigma_mm);
      sigma_max_ = std::max(sigma_max_, point.sigma_mm);
    }
  }
  if (!(sigma_min_ <= sigma_max_)) sigma_min_ = sigma_max_ = 0.0;
}

void Path3dView::highlight(int seam_id, int point_index) {
  std::optional<std::pair<int, int>> next;
  for (const auto& path : paths_) {
    if (path.seam_id == seam_id && point_index >= 0 && point_index < static_cast<int>(path.points.size())) {
      next = std::make_pair(seam_id, point_index);
    }
  }
  if (next == highlight_) return;
  highlight_ = next;
  update();
}

void Path3dView::setRobotPose(const Isometry3& world_from_flange) {
  const bool first = !world_from_flange_.has_value();
  world_from_flange_ = world_from_flange;
  if (first && paths_.empty()) fitToContent();
  update();
}

void Path3dView::clearRobotPose() {
  world_from_flange_.reset();
  update();
}

void Path3dView::setToolFramesVisible(bool visible) {
  tool_frames_ = visible;
  update();
}

void Path3dView::setView(double azimuth_deg, double elevation_deg) {
  azimuth_deg_ = std::remainder(azimuth_deg, 360.0);
  elevation_deg_ = std::clamp(elevation_deg, -90.0, 90.0);
  update();
  Q_EMIT viewChanged();
}

void Path3dView::setScale(double pixels_per_mm) {
  if (!(pixels_per_mm > 0.0) || !std::isfinite(pixels_per_mm)) return;
  scale_ = std::clamp(pixels_per_mm, 1e-4, 1e4);
  update();
  Q_EMIT viewChanged();
}

void Path3dView::setCentre(const Eigen::Vector3d& centre) {
  centre_ = centre;
  update();
  Q_EMIT viewChanged();
}

void Path3dView::fitToContent() {
  Eigen::AlignedBox3d box;
  for (const auto& path : paths_) {
    for (const auto& point : path.points) box.extend(point.position);
  }
  if (box.isEmpty() && world_from_flange_) {
    box.extend(world_from_flange_->translation());
    box.extend(Eigen::Vector3d::Zero());  // the robot's base
  }
  if (box.isEmpty()) {
    centre_.setZero();
    extent_mm_ = 100.0;
    scale_ = 1.0;
  } else {
    centre_ = box.center();
    extent_mm_ = std::max(box.diagonal().norm(), 10.0);
    const double usable = std::max(50, std::min(width() - kLegendWidth, height()) - 40);
    scale_ = usable / extent_mm_;
  }
  update();
  Q_EMIT viewChanged();
}

Path3dView::Screen Path3dView::toScreen(const Eigen::Vector3d& point, const QSize& size) const {
  const double a = azimuth_deg_ * kPi / 180.0, e = elevation_deg_ * kPi / 180.0;
  const Eigen::Vector3d p = point - centre_;
  // Turn the scene by -azimuth about z, then look along +y1 tilted down by the elevation.
  const double x1 = std::cos(a) * p.x() + std::sin(a) * p.y();
  const double y1 = -std::sin(a) * p.x() + std::cos(a) * p.y();
  const double up = std::cos(e) * p.z() + std::sin(e) * y1;
  const double depth = -std::cos(e) * y1 + std::sin(e) * p.z();
  const double cx = (size.width() - kLegendWidth) / 2.0, cy = size.height() / 2.0;
  return {cx + scale_ * x1, cy - scale_ * up, depth};
}

QPointF Path3dView::project(const Eigen::Vector3d& point) const {
  return project(point, size());
}

QPointF Path3dView::project(const Eigen::Vector3d& point, const QSize& size) const {
  const Screen s = toScreen(point, size);
  return {s.x, s.y};
}

std::optional<std::pair<int, int>> Path3dView::pointAt(const QPointF& pixel, double radius_px) const {
  std::optional<std::pair<int, int>> best;
  double best_distance = radius_px;
  for (const auto& path : paths_) {
    for (std::size_t i = 0; i < path.points.size(); ++i) {
      const QPointF q = project(path.points[i].position);
      const double d = std::hypot(q.x() - pixel.x(), q.y() - pixel.y());
      if (d <= best_distance) {
        best_distance = d;
        best = std::make_pair(path.seam_id, static_cast<int>(i));
      }
    }
  }
  return best;
}

QColor Path3dView::sigmaColour(double sigma_mm) const {
  const double span = sigma_max_ - sigma_min_;
  double t = span > 0.0 ? (sigma_mm - sigma_min_) / span : 0.0;
  t = std::clamp(std::isfinite(t) ? t : 1.0, 0.0, 1.0);
  // Blue (small sigma) -> cyan -> yellow -> red (large): hue 240 deg down to 0.
  return QColor::fromHsvF(static_cast<float>((1.0 - t) * 240.0 / 360.0), 0.9f, 0.95f);
}

QImage Path3dView::render(const QSize& size) const {
  QImage image(size.expandedTo(QSize(1, 1)), QImage::Format_ARGB32_Premultiplied);
  image.fill(QColor(250, 250, 250));
  QPainter painter(&image);
  paintScene(painter, image.size());
  return image;
}

bool Path3dView::exportPng(const QString& file) {
  const QImage image = render(size());
  const Status written = writeFileAtomically(file.toStdString(), [&](const std::filesystem::path& temporary) {
    if (!image.save(QString::fromStdString(temporary.string()), "PNG")) {
      return Status::error("cannot encode the 3D view as PNG");
    }
    return Status::ok();
  });
  last_error_ = written ? QString() : QString::fromStdString(written.message());
  return written.isOk();
}

void Path3dView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), QColor(250, 250, 250));
  paintScene(painter, size());
}

void Path3dView::paintScene(QPainter& painter, const QSize& size) const {
  painter.setRenderHint(QPainter::Antialiasing, true);
  const double triad = std::max(extent_mm_ * 0.04, 2.0);
  for (const auto& path : paths_) {
    const QColor colour = seamColour(path.colour);
    // The seam: consecutive points of one stretch joined.
    painter.setPen(QPen(colour, 2.0));
    for (std::size_t i = 1; i < path.points.size(); ++i) {
      if (path.points[i].polyline != path.points[i - 1].polyline) continue;
      painter.drawLine(project(path.points[i - 1].position, size), project(path.points[i].position, size));
    }
    if (tool_frames_) {
      for (const auto& point : path.points) {
        const QPointF origin = project(point.position, size);
        const QColor axes[3] = {QColor(220, 40, 40), QColor(30, 160, 30), QColor(40, 80, 230)};
        for (int k = 0; k < 3; ++k) {
          painter.setPen(QPen(axes[k], 1.2));
          painter.drawLine(origin, project(point.position + triad * point.rotation.col(k), size));
        }
      }
    }
    for (const auto& point : path.points) {
      painter.setPen(QPen(colour.darker(130), 1.0));
      painter.setBrush(sigmaColour(point.sigma_mm));
      painter.drawEllipse(project(point.position, size), 3.5, 3.5);
    }
  }
  if (highlight_) {
    for (const auto& path : paths_) {
      if (path.seam_id != highlight_->first) continue;
      const QPointF centre = project(path.points[static_cast<std::size_t>(highlight_->second)].position, size);
      painter.setBrush(Qt::NoBrush);
      painter.setPen(QPen(QColor(0, 0, 0), 4.0));
      painter.drawEllipse(centre, 9.0, 9.0);
      painter.setPen(QPen(QColor(255, 0, 255), 2.0));
      painter.drawEllipse(centre, 9.0, 9.0);
    }
  }
  paintRobot(painter, size);
  paintAxes(painter, size);
  paintLegend(painter, size);
}

void Path3dView::paintRobot(QPainter& painter, const QSize& size) const {
  if (!world_from_flange_) return;
  const Isometry3& pose = *world_from_flange_;
  const Eigen::Vector3d flange = pose.translation();
  // A simple arm marker: base, a point above it at the flange's height, the flange.
  const Eigen::Vector3d base = Eigen::Vector3d::Zero();
  const Eigen::Vector3d shoulder(0, 0, std::max(flange.z(), 0.0) + 200.0);
  painter.setPen(QPen(QColor(120, 120, 120), 3.0, Qt::SolidLine, Qt::RoundCap));
  painter.drawLine(project(base, size), project(shoulder, size));
  painter.drawLine(project(shoulder, size), project(flange, size));
  painter.setBrush(QColor(120, 120, 120));
  painter.drawEllipse(project(base, size), 5.0, 5.0);
  const double length = std::max(extent_mm_ * 0.12, 10.0);
  const QColor axes[3] = {QColor(220, 40, 40), QColor(30, 160, 30), QColor(40, 80, 230)};
  const char* names[3] = {"x", "y", "z"};
  const QPointF origin = project(flange, size);
  for (int k = 0; k < 3; ++k) {
    const QPointF tip = project(flange + length * pose.linear().col(k), size);
    painter.setPen(QPen(axes[k], 2.5));
    painter.drawLine(origin, tip);
    painter.drawText(tip + QPointF(3, -3), QString::fromLatin1(names[k]));
  }
  painter.setPen(QColor(60, 60, 60));
  painter.drawText(origin + QPointF(6, 14), tr("W_T_F"));
}

void Path3dView::paintAxes(QPainter& painter, const QSize& size) const {
  // Orientation gizmo in the lower-left corner: the frame's axes as the view turns them.
  const QPointF anchor(40, size.height() - 40);
  const double a = azimuth_deg_ * kPi / 180.0, e = elevation_deg_ * kPi / 180.0;
  const QColor axes[3] = {QColor(220, 40, 40), QColor(30, 160, 30), QColor(40, 80, 230)};
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(k);
    const double x1 = std::cos(a) * d.x() + std::sin(a) * d.y();
    const double y1 = -std::sin(a) * d.x() + std::cos(a) * d.y();
    const double up = std::cos(e) * d.z() + std::sin(e) * y1;
    const QPointF tip = anchor + QPointF(26 * x1, -26 * up);
    painter.setPen(QPen(axes[k], 2.0));
    painter.drawLine(anchor, tip);
    painter.drawText(tip + QPointF(2, 4), QString::fromLatin1(names[k]));
  }
  // Scale bar and the frame name.
  const double bar_mm = niceLength(100.0 / scale_);
  const double bar_px = bar_mm * scale_;
  const QPointF left(80, size.height() - 16);
  painter.setPen(QPen(QColor(40, 40, 40), 1.5));
  painter.drawLine(left, left + QPointF(bar_px, 0));
  painter.drawLine(left + QPointF(0, -4), left + QPointF(0, 4));
  painter.drawLine(left + QPointF(bar_px, -4), left + QPointF(bar_px, 4));
  painter.drawText(left + QPointF(4, -6), tr("%1 mm").arg(bar_mm));
  QString frame = paths_.empty() ? QString() : QString::fromStdString(paths_.front().frame);
  if (!frame.isEmpty()) painter.drawText(QPointF(8, 16), tr("frame: %1").arg(frame));
}

void Path3dView::paintLegend(QPainter& painter, const QSize& size) const {
  bool any = false;
  for (const auto& path : paths_) any = any || !path.points.empty();
  if (!any) return;
  const QRectF bar(size.width() - kLegendWidth + 12, 30, 14, std::max(40, size.height() - 80));
  QLinearGradient gradient(bar.bottomLeft(), bar.topLeft());
  for (int i = 0; i <= 8; ++i) {
    const double t = i / 8.0;
    gradient.setColorAt(t, sigmaColour(sigma_min_ + t * (sigma_max_ - sigma_min_)));
  }
  painter.setPen(QColor(60, 60, 60));
  painter.setBrush(gradient);
  painter.drawRect(bar);
  painter.drawText(QPointF(bar.left() - 4, bar.top() - 10), tr("σ mm"));
  painter.drawText(QPointF(bar.right() + 3, bar.top() + 8), QString::number(sigma_max_, 'g', 3));
  painter.drawText(QPointF(bar.right() + 3, bar.bottom()), QString::number(sigma_min_, 'g', 3));
}

void Path3dView::mousePressEvent(QMouseEvent* event) {
  drag_start_ = last_mouse_ = event->position().toPoint();
  dragging_ = false;
}

void Path3dView::mouseMoveEvent(QMouseEvent* event) {
  const QPoint now = event->position().toPoint();
  const QPoint delta = now - last_mouse_;
  last_mouse_ = now;
  if ((now - drag_start_).manhattanLength() > 3) dragging_ = true;
  if (!dragging_) return;
  if (event->buttons() & Qt::LeftButton) {
    setView(azimuth_deg_ - 0.5 * delta.x(), elevation_deg_ + 0.5 * delta.y());
  } else if (event->buttons() & (Qt::RightButton | Qt::MiddleButton)) {
    // Pan: move the centre against the mouse in the view plane.
    const double a = azimuth_deg_ * kPi / 180.0, e = elevation_deg_ * kPi / 180.0;
    const Eigen::Vector3d right(std::cos(a), std::sin(a), 0.0);
    const Eigen::Vector3d up(-std::sin(e) * std::sin(a), std::sin(e) * std::cos(a), std::cos(e));
    setCentre(centre_ - (delta.x() * right - delta.y() * up) / scale_);
  }
}

void Path3dView::mouseReleaseEvent(QMouseEvent* event) {
  if (!dragging_ && event->button() == Qt::LeftButton) {
    if (const auto hit = pointAt(event->position())) {
      highlight(hit->first, hit->second);
      Q_EMIT pointClicked(hit->first, hit->second);
    }
  }
  dragging_ = false;
}

void Path3dView::mouseDoubleClickEvent(QMouseEvent*) {
  fitToContent();
}

void Path3dView::wheelEvent(QWheelEvent* event) {
  const double steps = event->angleDelta().y() / 120.0;
  if (steps != 0.0) setScale(scale_ * std::pow(1.15, steps));
  event->accept();
}

}  // namespace seampilot::gui
