#include "seampilot/core/calibration_board.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/aruco/charuco.hpp>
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

struct DictionaryEntry {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
  int size;
};

constexpr DictionaryEntry kDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50, 50},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100, 100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250, 250},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000, 1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50, 50},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100, 100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250, 250},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000, 1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50, 50},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100, 100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250, 250},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000, 1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50, 50},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100, 100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250, 250},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000, 1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL, 1024},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5, 30},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9, 35},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10, 2320},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11, 587},
};

std::string upper(std::string text) {
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

// "DICT_5X5_100", "5x5_100", "apriltag_36h11": case does not matter, "DICT_" is optional.
const DictionaryEntry* findDictionary(const std::string& name) {
  std::string wanted = upper(name);
  if (wanted.rfind("DICT_", 0) != 0) wanted = "DICT_" + wanted;
  for (const auto& entry : kDictionaries)
    if (upper(entry.name) == wanted) return &entry;
  return nullptr;
}

cv::Ptr<cv::aruco::CharucoBoard> makeCharucoBoard(const BoardSpec& spec, const DictionaryEntry& dictionary) {
  return cv::aruco::CharucoBoard::create(spec.cols + 1, spec.rows + 1, static_cast<float>(spec.square_mm),
                                         static_cast<float>(spec.marker_mm),
                                         cv::aruco::getPredefinedDictionary(dictionary.id));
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

// Distance from each point to its nearest other point (ChArUco corners: about one square).
std::vector<double> nearestDistances(const std::vector<cv::Point2f>& points) {
  std::vector<double> distances(points.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < points.size(); ++i)
    for (size_t j = 0; j < points.size(); ++j)
      if (i != j) distances[i] = std::min(distances[i], static_cast<double>(cv::norm(points[i] - points[j])));
  return distances;
}

void refineCornersBySymmetryImpl(const cv::Mat& grey, std::vector<cv::Point2f>& corners,
                                 const std::vector<double>& neighbour_distance_px,
                                 const BoardDetectionOptions& options);

Result<BoardDetection> detectCharuco(const cv::Mat& grey, const BoardSpec& spec, const DictionaryEntry& dictionary,
                                     const BoardDetectionOptions& options, BoardDetection detection) {
  const cv::Ptr<cv::aruco::CharucoBoard> board = makeCharucoBoard(spec, dictionary);
  const cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  try {
    cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids, parameters, rejected);
    // Markers missed at first, found again where the board layout says they must be.
    if (!marker_ids.empty())
      cv::aruco::refineDetectedMarkers(grey, board, marker_corners, marker_ids, rejected, cv::noArray(), cv::noArray(),
                                       10.0f, 3.0f, true, cv::noArray(), parameters);
    detection.markers_found = static_cast<int>(marker_ids.size());
    if (marker_ids.empty()) return detection;
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids);
  } catch (const cv::Exception& e) {
    return Status::error("board '" + spec.toString() + "': ChArUco detection failed: " + e.msg);
  }
  if (static_cast<int>(ids.size()) < kMinPartialBoardPoints) return detection;
  // interpolateCornersCharuco stops cornerSubPix at 0.1 px; refine to convergence. Half-window:
  // 90 % of the marker-free margin round a corner (an X-corner's window must not reach a marker).
  const double margin = 0.5 * (spec.square_mm - spec.marker_mm) / spec.square_mm;
  const std::vector<double> spacing = nearestDistances(corners);
  for (size_t k = 0; k < corners.size(); ++k) {
    const int half_window = std::max(2, static_cast<int>(0.9 * margin * spacing[k]));
    std::vector<cv::Point2f> one = {corners[k]};
    cv::cornerSubPix(grey, one, cv::Size(std::min(half_window, 10), std::min(half_window, 10)), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-4));
    if (cv::norm(one[0] - corners[k]) < 0.5 * half_window) corners[k] = one[0];
  }
  detection.method = "charuco+cornerSubPix";
  if (options.symmetry_refinement) {
    // The symmetry disc stays inside the marker-free margin (radius <= 0.9 sqrt(2) margin):
    // a point-symmetric pair of white quadrants holds two different markers.
    std::vector<cv::Point2f> refinable;
    std::vector<double> distances;
    std::vector<size_t> index;
    for (size_t k = 0; k < corners.size(); ++k) {
      const double radius = 0.9 * std::sqrt(2.0) * margin * spacing[k];
      if (radius < 2.0) continue;
      refinable.push_back(corners[k]);
      distances.push_back(std::min(radius, options.window_fraction * spacing[k]) / options.window_fraction);
      index.push_back(k);
    }
    if (!refinable.empty()) {
      refineCornersBySymmetryImpl(grey, refinable, distances, options);
      for (size_t i = 0; i < index.size(); ++i) corners[index[i]] = refinable[i];
      detection.method = "charuco+symmetry";
    }
  }
  std::vector<size_t> order(ids.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ids[a] < ids[b]; });
  for (size_t i : order) {
    detection.point_ids.push_back(ids[i]);
    detection.image_points.push_back(corners[i]);
  }
  if (boardPointsCollinear(spec.objectPointsOf(detection.point_ids))) {
    detection.point_ids.clear();
    detection.image_points.clear();
    detection.method.clear();
    return detection;
  }
  detection.found = true;
  return detection;
}

}  // namespace

std::string BoardSpec::toString() const {
  std::ostringstream out;
  out << kindName(kind) << ":" << cols << "x" << rows << ":" << square_mm;
  if (kind == BoardKind::kCharuco) out << ":" << marker_mm << ":" << dictionary;
  return out.str();
}

std::vector<cv::Point3f> BoardSpec::objectPointsOf(const std::vector<int>& point_ids) const {
  std::vector<cv::Point3f> all = objectPoints();
  if (point_ids.empty()) return all;
  std::vector<cv::Point3f> points;
  points.reserve(point_ids.size());
  for (int id : point_ids) {
    SP_CHECK(id >= 0 && id < pointCount(), "board point id out of range");
    points.push_back(all[static_cast<size_t>(id)]);
  }
  return points;
}

bool boardPointsCollinear(const std::vector<cv::Point3f>& points) {
  if (points.size() < 3) return true;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += Eigen::Vector2d(p.x, p.y);
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector2d d = Eigen::Vector2d(p.x, p.y) - mean;
    scatter += d * d.transpose();
  }
  // Smallest over largest spread: grid points on one line give 0 up to rounding.
  const double trace = scatter.trace();
  const double det = scatter.determinant();
  const double smallest = 0.5 * (trace - std::sqrt(std::max(0.0, trace * trace - 4 * det)));
  return !(trace > 0) || smallest <= 1e-6 * trace;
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
      "charuco:COLSxROWS:SQUARE_MM[:MARKER_MM[:DICT]], COLSxROWS inner corners)";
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
  if (spec.kind == BoardKind::kCharuco && (parts.size() < 3 || parts.size() > 5)) {
    return Status::error(prefix + "3 to 5 ':'-separated fields needed, got " + std::to_string(parts.size()) + usage);
  }
  if (spec.kind != BoardKind::kCharuco && parts.size() != 3) {
    return Status::error(prefix + "3 ':'-separated fields needed, got " + std::to_string(parts.size()) + usage);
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
    const std::string marker = parts.size() > 3 ? parts[3] : "";
    spec.marker_mm = 0.75 * spec.square_mm;  // empty or absent: the default
    if (!marker.empty() && !parsePositiveDouble(marker, spec.marker_mm))
      return Status::error(prefix + "MARKER_MM '" + marker + "' is not a positive number");
    if (spec.marker_mm >= spec.square_mm)
      return Status::error(prefix + "MARKER_MM " + marker + " must be smaller than SQUARE_MM " + parts[2]);
    const int markers = spec.charucoMarkerCount();
    if (parts.size() == 5) {
      const DictionaryEntry* entry = findDictionary(parts[4]);
      if (entry == nullptr) {
        return Status::error(prefix + "unknown dictionary '" + parts[4] +
                             "' (DICT_4X4_50 ... DICT_7X7_1000, DICT_ARUCO_ORIGINAL, DICT_APRILTAG_16h5, 25h9, 36h10, "
                             "36h11)");
      }
      if (entry->size < markers) {
        return Status::error(prefix + "dictionary '" + parts[4] + "' holds " + std::to_string(entry->size) +
                             " markers, the board needs " + std::to_string(markers));
      }
      spec.dictionary = entry->name;
    } else {
      for (const char* name : {"DICT_4X4_50", "DICT_4X4_100", "DICT_4X4_250", "DICT_4X4_1000"}) {
        if (findDictionary(name)->size >= markers) {
          spec.dictionary = name;
          break;
        }
      }
      if (spec.dictionary.empty()) {
        return Status::error(prefix + "the board needs " + std::to_string(markers) +
                             " markers, more than DICT_4X4_1000 holds; name a larger DICT");
      }
    }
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
  refineCornersBySymmetryImpl(grey, corners, neighbour_distance_px, options);
}

namespace {
void refineCornersBySymmetryImpl(const cv::Mat& grey, std::vector<cv::Point2f>& corners,
                                 const std::vector<double>& neighbour_distance_px,
                                 const BoardDetectionOptions& options) {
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
}  // namespace

Result<BoardDetection> detectBoard(const cv::Mat& image, const BoardSpec& spec, const BoardDetectionOptions& options) {
  if (image.empty()) return Status::error("empty image");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    return Status::error("image must be 8- or 16-bit (got OpenCV depth " + std::to_string(image.depth()) + ")");
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)
    return Status::error("image must be grey or BGR (got " + std::to_string(image.channels()) + " channels)");
  const cv::Mat grey = toGrey(image);
  BoardDetection detection;
  detection.image_size = grey.size();
  if (spec.kind == BoardKind::kCharuco) {
    const DictionaryEntry* dictionary = findDictionary(spec.dictionary);
    if (dictionary == nullptr)
      return Status::error("board '" + spec.toString() + "': unknown ChArUco dictionary '" + spec.dictionary + "'");
    if (!(spec.marker_mm > 0 && spec.marker_mm < spec.square_mm))
      return Status::error("board '" + spec.toString() + "': MARKER_MM must be in (0, SQUARE_MM)");
    return detectCharuco(grey, spec, *dictionary, options, std::move(detection));
  }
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

namespace {

// Renders the board plane z = 0: shade(x, y) gives the board's grey level at a board point or
// a negative value off the board (background). S x S samples per pixel, pixel centres at
// integer coordinates, exact ray-plane intersection per sample.
template <typename Shade>
cv::Mat renderBoardPlane(const PinholeCamera& camera, const Isometry3& camera_from_board,
                         const BoardRenderOptions& options, const Shade& shade) {
  SP_CHECK(camera.validate().isOk(), camera.validate().message());
  SP_CHECK(options.supersample >= 1 && options.supersample <= 16);
  const UndistortionMap undistortion(camera);
  const Eigen::Matrix3d rotation = camera_from_board.rotation();
  const Eigen::Vector3d origin = camera_from_board.translation();
  const Eigen::Vector3d normal = rotation.col(2);
  const double plane_offset = normal.dot(origin);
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
              const double shaded = shade(board.x(), board.y());
              if (shaded >= 0) value = shaded;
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

}  // namespace

cv::Mat renderChessboard(const BoardSpec& spec, const PinholeCamera& camera, const Isometry3& camera_from_board,
                         const BoardRenderOptions& options) {
  const double s = spec.square_mm;
  const double min_x = -2 * s, min_y = -2 * s;
  const double max_x = (spec.cols + 1) * s, max_y = (spec.rows + 1) * s;
  return renderBoardPlane(camera, camera_from_board, options, [&](double x, double y) {
    if (!(x >= min_x && x < max_x && y >= min_y && y < max_y)) return -1.0;
    const int sx = static_cast<int>(std::floor(x / s)) + 1;
    const int sy = static_cast<int>(std::floor(y / s)) + 1;
    if (sx >= 0 && sx <= spec.cols && sy >= 0 && sy <= spec.rows && (sx + sy) % 2 == 0) return options.dark;
    return options.light;
  });
}

cv::Mat renderCharucoBoard(const BoardSpec& spec, const PinholeCamera& camera, const Isometry3& camera_from_board,
                           const BoardRenderOptions& options) {
  SP_CHECK(spec.kind == BoardKind::kCharuco, "renderCharucoBoard needs a ChArUco spec");
  const DictionaryEntry* dictionary = findDictionary(spec.dictionary);
  SP_CHECK(dictionary != nullptr, "unknown ChArUco dictionary '" + spec.dictionary + "'");
  constexpr int kPixelsPerSquare = 100;
  cv::Mat drawn;
  makeCharucoBoard(spec, *dictionary)
      ->draw(cv::Size((spec.cols + 1) * kPixelsPerSquare, (spec.rows + 1) * kPixelsPerSquare), drawn, 0, 1);
  const double s = spec.square_mm;
  const double scale = kPixelsPerSquare / s;
  // OpenCV's board frame has its origin at the drawn image's top-left, one square before
  // corner 0 in x and y; a white margin of one square surrounds the squares.
  return renderBoardPlane(camera, camera_from_board, options, [&](double x, double y) {
    const double bx = x + s, by = y + s;
    if (!(bx >= -s && bx < (spec.cols + 2) * s && by >= -s && by < (spec.rows + 2) * s)) return -1.0;
    const int px = static_cast<int>(std::floor(bx * scale));
    const int py = static_cast<int>(std::floor(by * scale));
    if (px < 0 || py < 0 || px >= drawn.cols || py >= drawn.rows) return options.light;
    return drawn.at<uchar>(py, px) < 128 ? options.dark : options.light;
  });
}

}  // namespace seampilot
