#include "seampilot/core/calibration_board.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "seampilot/core/scene_synth.h"

namespace seampilot {
namespace {

std::string kindName(BoardKind kind) {
  switch (kind) {
    case BoardKind::kChessboard:
      return "chessboard";
    case BoardKind::kCircles:
      return "circles";
    case BoardKind::kAsymmetricCircles:
      return "acircles";
    case BoardKind::kCharuco:
      return "charuco";
  }
  return "?";
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream stream(text);
  while (std::getline(stream, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

bool parsePositiveInt(const std::string& text, int& value) {
  if (text.empty() || text.size() > 6) return false;
  for (char c : text)
    if (c < '0' || c > '9') return false;
  value = std::stoi(text);
  return value > 0;
}

bool parsePositiveDouble(const std::string& text, double& value) {
  if (text.empty()) return false;
  try {
    size_t used = 0;
    value = std::stod(text, &used);
    return used == text.size() && std::isfinite(value) && value > 0.0;
  } catch (const std::exception&) {
    return false;
  }
}

cv::Mat toGrey(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = image;
  }
  if (grey.depth() == CV_16U) {
    cv::Mat eight;
    grey.convertTo(eight, CV_8U, 1.0 / 257.0);
    return eight;
  }
  return grey;
}

// Bilinear sample with its gradient. Contract: 0 <= x < cols - 1, 0 <= y < rows - 1.
inline void sampleBilinear(const cv::Mat& image, double x, double y, double& value, double& gx, double& gy) {
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0;
  const double fy = y - y0;
  const float* row0 = image.ptr<float>(y0);
  const float* row1 = image.ptr<float>(y0 + 1);
  const double a = row0[x0], b = row0[x0 + 1], c = row1[x0], d = row1[x0 + 1];
  value = a * (1 - fx) * (1 - fy) + b * fx * (1 - fy) + c * (1 - fx) * fy + d * fx * fy;
  gx = (b - a) * (1 - fy) + (d - c) * fy;
  gy = (c - a) * (1 - fx) + (d - b) * fx;
}

double meanAround(const cv::Mat& grey, cv::Point2f centre, int radius) {
  const int x0 = static_cast<int>(std::lround(centre.x));
  const int y0 = static_cast<int>(std::lround(centre.y));
  if (x0 - radius < 0 || y0 - radius < 0 || x0 + radius >= grey.cols || y0 + radius >= grey.rows) return -1.0;
  return cv::mean(grey(cv::Rect(x0 - radius, y0 - radius, 2 * radius + 1, 2 * radius + 1)))[0];
}

// See BoardDetection. The squares compared are the inner ones at the two ends of the grid
// (always in the image, unlike the squares outside it); the one at corner 0 has the colour of
// the square outside corner 0, and when COLS + ROWS is odd the two differ.
void canonicalOrder(const cv::Mat& grey, std::vector<cv::Point2f>& corners, int cols, int rows) {
  const auto n = corners.size();
  bool reverse = corners[0].x > corners[n - 1].x;
  if ((cols + rows) % 2 == 1 && cols > 1 && rows > 1) {
    const auto c = static_cast<size_t>(cols);
    const cv::Point2f inside_first = 0.25f * (corners[0] + corners[1] + corners[c] + corners[c + 1]);
    const cv::Point2f inside_last = 0.25f * (corners[n - 1] + corners[n - 2] + corners[n - 1 - c] + corners[n - 2 - c]);
    const double step = cv::norm(corners[1] - corners[0]);
    const int radius = std::max(1, static_cast<int>(step * 0.15));
    const double a = meanAround(grey, inside_first, radius);
    const double b = meanAround(grey, inside_last, radius);
    if (a >= 0 && b >= 0 && std::abs(a - b) > 10.0) reverse = a > b;
  }
  if (reverse) std::reverse(corners.begin(), corners.end());
}

}  // namespace

std::string BoardSpec::toString() const {
  std::ostringstream out;
  out << kindName(kind) << ":" << cols << "x" << rows << ":" << square_mm;
  if (kind == BoardKind::kCharuco) out << ":" << marker_mm;
  return out.str();
}

std::vector<cv::Point3f> BoardSpec::objectPoints() const {
  std::vector<cv::Point3f> points;
  points.reserve(static_cast<size_t>(pointCount()));
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const double x = kind == BoardKind::kAsymmetricCircles ? (2 * i + j % 2) * square_mm : i * square_mm;
      points.emplace_back(static_cast<float>(x), static_cast<float>(j * square_mm), 0.0f);
    }
  }
  return points;
}

std::vector<Eigen::Vector3d> BoardSpec::objectPointsEigen() const {
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const double x = kind == BoardKind::kAsymmetricCircles ? (2 * i + j % 2) * square_mm : i * square_mm;
      points.emplace_back(x, j * square_mm, 0.0);
    }
  }
  return points;
}

double BoardSpec::gridWidthMm() const {
  return (kind == BoardKind::kAsymmetricCircles ? 2 * (cols - 1) + 1 : cols - 1) * square_mm;
}
double BoardSpec::gridHeightMm() const {
  return (rows - 1) * square_mm;
}

Result<BoardSpec> parseBoardSpec(const std::string& text) {
  const std::string prefix = "board '" + text + "': ";
  const std::string usage =
      " (expected chessboard:COLSxROWS:SQUARE_MM, circles:COLSxROWS:SPACING_MM, acircles:COLSxROWS:SPACING_MM or "
      "charuco:COLSxROWS:SQUARE_MM:MARKER_MM)";
  const std::vector<std::string> parts = split(text, ':');
  if (parts.empty() || parts[0].empty()) return Status::error(prefix + "empty board type" + usage);
  BoardSpec spec;
  if (parts[0] == "chessboard") {
    spec.kind = BoardKind::kChessboard;
  } else if (parts[0] == "circles") {
    spec.kind = BoardKind::kCircles;
  } else if (parts[0] == "acircles") {
    spec.kind = BoardKind::kAsymmetricCircles;
  } else if (parts[0] == "charuco") {
    spec.kind = BoardKind::kCharuco;
  } else {
    return Status::error(prefix + "unknown board type '" + parts[0] + "'" + usage);
  }
  const size_t expected = spec.kind == BoardKind::kCharuco ? 4 : 3;
  if (parts.size() != expected) {
    return Status::error(prefix + std::to_string(expected) + " ':'-separated fields needed, got " +
                         std::to_string(parts.size()) + usage);
  }
  const size_t x = parts[1].find('x');
  if (x == std::string::npos) return Status::error(prefix + "size '" + parts[1] + "' is not COLSxROWS" + usage);
  if (!parsePositiveInt(parts[1].substr(0, x), spec.cols))
    return Status::error(prefix + "COLS '" + parts[1].substr(0, x) + "' is not a positive integer");
  if (!parsePositiveInt(parts[1].substr(x + 1), spec.rows))
    return Status::error(prefix + "ROWS '" + parts[1].substr(x + 1) + "' is not a positive integer");
  const int min_count = spec.kind == BoardKind::kChessboard || spec.kind == BoardKind::kCharuco ? 2 : 3;
  if (spec.cols < min_count || spec.rows < min_count || spec.cols * spec.rows < 6) {
    return Status::error(prefix + "size " + parts[1] + " is too small (each side >= " + std::to_string(min_count) +
                         ", at least 6 points)");
  }
  if (spec.kind == BoardKind::kChessboard && spec.cols == spec.rows) {
    return Status::error(prefix + "a square chessboard (" + parts[1] +
                         ") has no defined orientation; use one with COLS != ROWS");
  }
  if (!parsePositiveDouble(parts[2], spec.square_mm))
    return Status::error(prefix + "size in mm '" + parts[2] + "' is not a positive number");
  if (spec.kind == BoardKind::kCharuco) {
    if (!parsePositiveDouble(parts[3], spec.marker_mm))
      return Status::error(prefix + "MARKER_MM '" + parts[3] + "' is not a positive number");
    if (spec.marker_mm >= spec.square_mm)
      return Status::error(prefix + "MARKER_MM " + parts[3] + " must be smaller than SQUARE_MM " + parts[2]);
  }
  return spec;
}

std::vector<double> gridNeighbourDistances(const std::vector<cv::Point2f>& points, int cols, int rows) {
  SP_CHECK_EQ(static_cast<int>(points.size()), cols * rows);
  std::vector<double> distances(points.size(), std::numeric_limits<double>::infinity());
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const int k = j * cols + i;
      auto consider = [&](int other) {
        distances[k] = std::min(distances[k], static_cast<double>(cv::norm(points[k] - points[other])));
      };
      if (i > 0) consider(k - 1);
      if (i + 1 < cols) consider(k + 1);
      if (j > 0) consider(k - cols);
      if (j + 1 < rows) consider(k + cols);
    }
  }
  return distances;
}

void refineCornersBySymmetry(const cv::Mat& grey, std::vector<cv::Point2f>& corners,
                             const std::vector<double>& neighbour_distance_px, const BoardDetectionOptions& options) {
  SP_CHECK(grey.type() == CV_8UC1, "grey image must be CV_8UC1");
  SP_CHECK_EQ(corners.size(), neighbour_distance_px.size());
  cv::Mat image;
  grey.convertTo(image, CV_32F);
  if (options.blur_sigma_px > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), options.blur_sigma_px);
  for (size_t k = 0; k < corners.size(); ++k) {
    const double radius = std::clamp(options.window_fraction * neighbour_distance_px[k], 3.0, 15.0);
    const int n = static_cast<int>(std::ceil(radius));
    const double weight_scale = 1.0 / (2.0 * (radius / 2) * (radius / 2));
    double cx = corners[k].x;
    double cy = corners[k].y;
    bool ok = true;
    for (int iteration = 0; iteration < 30; ++iteration) {
      if (cx - n < 0 || cy - n < 0 || cx + n >= image.cols - 1 || cy + n >= image.rows - 1) {
        ok = false;
        break;
      }
      double h00 = 0, h01 = 0, h11 = 0, g0 = 0, g1 = 0;
      // Each symmetric pair (d, -d) once: the upper half-disc.
      for (int j = 0; j <= n; ++j) {
        for (int i = -n; i <= n; ++i) {
          if (j == 0 && i <= 0) continue;
          const double rr = i * i + j * j;
          if (rr > radius * radius) continue;
          const double w = std::exp(-rr * weight_scale);
          double v1, gx1, gy1, v2, gx2, gy2;
          sampleBilinear(image, cx + i, cy + j, v1, gx1, gy1);
          sampleBilinear(image, cx - i, cy - j, v2, gx2, gy2);
          const double r = v1 - v2;
          const double j0 = gx1 - gx2;
          const double j1 = gy1 - gy2;
          h00 += w * j0 * j0;
          h01 += w * j0 * j1;
          h11 += w * j1 * j1;
          g0 += w * j0 * r;
          g1 += w * j1 * r;
        }
      }
      const double det = h00 * h11 - h01 * h01;
      if (!(det > 0)) {
        ok = false;
        break;
      }
      double dx = -(h11 * g0 - h01 * g1) / det;
      double dy = -(-h01 * g0 + h00 * g1) / det;
      const double step = std::hypot(dx, dy);
      if (step > 1.0) {
        dx /= step;
        dy /= step;
      }
      cx += dx;
      cy += dy;
      if (step < 1e-4) break;
    }
    if (ok && std::hypot(cx - corners[k].x, cy - corners[k].y) <= radius / 2) {
      corners[k] = cv::Point2f(static_cast<float>(cx), static_cast<float>(cy));
    }
  }
}

Result<BoardDetection> detectBoard(const cv::Mat& image, const BoardSpec& spec, const BoardDetectionOptions& options) {
  if (image.empty()) return Status::error("empty image");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    return Status::error("image must be 8- or 16-bit (got OpenCV depth " + std::to_string(image.depth()) + ")");
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)
    return Status::error("image must be grey or BGR (got " + std::to_string(image.channels()) + " channels)");
  if (spec.kind == BoardKind::kCharuco) {
    return Status::error("board '" + spec.toString() +
                         "': ChArUco detection needs OpenCV's aruco module, which this build does not link; use a "
                         "chessboard or circle grid");
  }
  const cv::Mat grey = toGrey(image);
  BoardDetection detection;
  detection.image_size = grey.size();
  const cv::Size pattern(spec.cols, spec.rows);
  std::vector<cv::Point2f> corners;

  if (spec.kind == BoardKind::kCircles || spec.kind == BoardKind::kAsymmetricCircles) {
    const int flags = spec.kind == BoardKind::kCircles ? cv::CALIB_CB_SYMMETRIC_GRID : cv::CALIB_CB_ASYMMETRIC_GRID;
    if (cv::findCirclesGrid(grey, pattern, corners, flags)) {
      // A symmetric grid reads the same turned by 180 degrees: number it from the left.
      if (spec.kind == BoardKind::kCircles && corners.front().x > corners.back().x)
        std::reverse(corners.begin(), corners.end());
      detection.found = true;
      detection.method = "circles-grid";
      detection.image_points = std::move(corners);
    }
    return detection;
  }

  bool found =
      cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  detection.method = "classic";
  if (!found && options.try_sector_based) {
    found = cv::findChessboardCornersSB(grey, pattern, corners,
                                        cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY | cv::CALIB_CB_NORMALIZE_IMAGE);
    detection.method = "sector-based";
  }
  if (!found) {
    detection.method.clear();
    return detection;
  }
  std::vector<double> spacing = gridNeighbourDistances(corners, spec.cols, spec.rows);
  const double min_spacing = *std::min_element(spacing.begin(), spacing.end());
  // cornerSubPix's half-window: a quarter of the smallest square, so it never reaches the
  // next corner (OpenCV's samples use 11, i.e. 23 x 23, which straddles small squares).
  const int half_window = std::clamp(static_cast<int>(min_spacing * 0.25), 2, 10);
  cv::cornerSubPix(grey, corners, cv::Size(half_window, half_window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-4));
  if (options.symmetry_refinement) {
    spacing = gridNeighbourDistances(corners, spec.cols, spec.rows);
    refineCornersBySymmetry(grey, corners, spacing, options);
    detection.method += "+symmetry";
  } else {
    detection.method += "+cornerSubPix";
  }
  canonicalOrder(grey, corners, spec.cols, spec.rows);
  detection.found = true;
  detection.image_points = std::move(corners);
  return detection;
}

cv::Mat renderChessboard(const BoardSpec& spec, const PinholeCamera& camera, const Isometry3& camera_from_board,
                         const BoardRenderOptions& options) {
  SP_CHECK(camera.validate().isOk(), camera.validate().message());
  SP_CHECK(options.supersample >= 1 && options.supersample <= 16);
  const UndistortionMap undistortion(camera);
  const Eigen::Matrix3d rotation = camera_from_board.rotation();
  const Eigen::Vector3d origin = camera_from_board.translation();
  const Eigen::Vector3d normal = rotation.col(2);
  const double plane_offset = normal.dot(origin);
  const double s = spec.square_mm;
  const double min_x = -2 * s, min_y = -2 * s;
  const double max_x = (spec.cols + 1) * s, max_y = (spec.rows + 1) * s;
  const int n = options.supersample;
  cv::Mat image(camera.height, camera.width, CV_32F);
  for (int v = 0; v < camera.height; ++v) {
    float* row = image.ptr<float>(v);
    for (int u = 0; u < camera.width; ++u) {
      double sum = 0.0;
      for (int b = 0; b < n; ++b) {
        for (int a = 0; a < n; ++a) {
          const double su = std::clamp(u - 0.5 + (a + 0.5) / n, -1.0, static_cast<double>(camera.width));
          const double sv = std::clamp(v - 0.5 + (b + 0.5) / n, -1.0, static_cast<double>(camera.height));
          const Eigen::Vector2d xy = undistortion.normalized(su, sv);
          const Eigen::Vector3d ray(xy.x(), xy.y(), 1.0);
          const double denominator = normal.dot(ray);
          double value = options.background;
          if (std::abs(denominator) > 1e-12) {
            const double t = plane_offset / denominator;
            if (t > 0) {
              const Eigen::Vector3d board = rotation.transpose() * (ray * t - origin);
              if (board.x() >= min_x && board.x() < max_x && board.y() >= min_y && board.y() < max_y) {
                value = options.light;
                const int sx = static_cast<int>(std::floor(board.x() / s)) + 1;
                const int sy = static_cast<int>(std::floor(board.y() / s)) + 1;
                if (sx >= 0 && sx <= spec.cols && sy >= 0 && sy <= spec.rows && (sx + sy) % 2 == 0) {
                  value = options.dark;
                }
              }
            }
          }
          sum += value;
        }
      }
      row[u] = static_cast<float>(sum / (n * n));
    }
  }
  return image;
}

}  // namespace seampilot
