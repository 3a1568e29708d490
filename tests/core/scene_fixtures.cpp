#include "scene_fixtures.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include "seampilot/core/seams.h"

namespace seampilot::test {

cv::Mat1b edgesForStyle(const cv::Mat& grey8, SeamStyle style) {
  cv::Mat1b edges;
  if (style == SeamStyle::kDarkLine) {
    cv::Mat1b dark = grey8 < 120;
    cv::ximgproc::thinning(dark, edges, cv::ximgproc::THINNING_ZHANGSUEN);
  } else {
    cv::Mat blurred;
    cv::GaussianBlur(grey8, blurred, cv::Size(9, 9), 2.0);
    cv::Canny(blurred, edges, 30, 60, 3, true);
  }
  return edges;
}

std::vector<Eigen::Vector3d> plateOutline(const Scene& scene, double spacing_mm) {
  const Eigen::Vector2d corners[4] = {scene.plate_min,
                                      {scene.plate_max.x(), scene.plate_min.y()},
                                      scene.plate_max,
                                      {scene.plate_min.x(), scene.plate_max.y()}};
  std::vector<Eigen::Vector3d> outline;
  for (int side = 0; side < 4; ++side) {
    const Eigen::Vector2d a = corners[side], b = corners[(side + 1) % 4];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing_mm)));
    for (int k = 0; k < steps; ++k)
      outline.push_back(scene.cameraPoint(a + (b - a) * (static_cast<double>(k) / steps)));
  }
  return outline;
}

void eraseNear(cv::Mat1b& edges, const std::vector<cv::Point2d>& outline, int radius) {
  constexpr int kShift = 4;
  std::vector<cv::Point> fixed;
  for (const auto& p : outline) fixed.emplace_back(cvRound(p.x * (1 << kShift)), cvRound(p.y * (1 << kShift)));
  cv::polylines(edges, fixed, true, cv::Scalar(0), 2 * radius + 1, cv::LINE_8, kShift);
}

std::vector<cv::Point> componentNear(const cv::Mat1b& edges, cv::Point2d pixel, int radius) {
  cv::Point best(-1, -1);
  double best_distance = std::numeric_limits<double>::infinity();
  for (int y = std::max(0, static_cast<int>(pixel.y) - radius);
       y <= std::min(edges.rows - 1, static_cast<int>(pixel.y) + radius); ++y) {
    for (int x = std::max(0, static_cast<int>(pixel.x) - radius);
         x <= std::min(edges.cols - 1, static_cast<int>(pixel.x) + radius); ++x) {
      if (!edges(y, x)) continue;
      const double d = std::hypot(x - pixel.x, y - pixel.y);
      if (d < best_distance) {
        best_distance = d;
        best = {x, y};
      }
    }
  }
  if (best.x < 0) return {};
  return traceSeedSeam(edges, best);
}

double distanceToPolyline(const Eigen::Vector3d& point, const std::vector<Eigen::Vector3d>& polyline, bool closed) {
  double best = std::numeric_limits<double>::infinity();
  const size_t n = polyline.size();
  const size_t segments = closed ? n : n - 1;
  for (size_t i = 0; i < segments; ++i) {
    const Eigen::Vector3d& a = polyline[i];
    const Eigen::Vector3d& b = polyline[(i + 1) % n];
    const Eigen::Vector3d ab = b - a;
    const double t = std::clamp((point - a).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
    best = std::min(best, (a + t * ab - point).norm());
  }
  return best;
}

ErrorStats errorAgainst(const std::vector<Eigen::Vector3d>& points, const SeamGroundTruth& truth) {
  ErrorStats stats;
  double sum = 0;
  for (const auto& p : points) {
    const double d = distanceToPolyline(p, truth.points, truth.closed);
    sum += d * d;
    stats.max = std::max(stats.max, d);
  }
  stats.count = points.size();
  stats.rms = points.empty() ? 0 : std::sqrt(sum / static_cast<double>(points.size()));
  stats.coverage = coverageOf(truth, points);
  return stats;
}

ErrorStats errorAgainst(const std::vector<Eigen::Vector3d>& points, const std::vector<SeamGroundTruth>& seams) {
  ErrorStats stats;
  double sum = 0;
  for (const auto& p : points) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto& seam : seams) d = std::min(d, distanceToPolyline(p, seam.points, seam.closed));
    sum += d * d;
    stats.max = std::max(stats.max, d);
  }
  stats.count = points.size();
  stats.rms = points.empty() ? 0 : std::sqrt(sum / static_cast<double>(points.size()));
  size_t samples = 0;
  for (const auto& seam : seams) {
    stats.coverage += coverageOf(seam, points) * static_cast<double>(seam.points.size());
    samples += seam.points.size();
  }
  if (samples > 0) stats.coverage /= static_cast<double>(samples);
  return stats;
}

double coverageOf(const SeamGroundTruth& truth, const std::vector<Eigen::Vector3d>& points) {
  size_t covered = 0;
  for (const auto& sample : truth.points) {
    for (const auto& p : points) {
      if ((p - sample).norm() < 1.0) {
        ++covered;
        break;
      }
    }
  }
  return truth.points.empty() ? 0.0 : static_cast<double>(covered) / static_cast<double>(truth.points.size());
}

}  // namespace seampilot::test
