#include "chessboard_grid_line.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace seampilot::test {
namespace {

// Column of the image line through p0, p1 at row y.
double columnAt(const cv::Point2d& p0, const cv::Point2d& p1, double y) {
  return p0.x + (p1.x - p0.x) * (y - p0.y) / (p1.y - p0.y);
}

// u_right - u_left of a rectified pair is this / depth.
double offsetTimesDepth(const StereoRectifier& rectifier) {
  return rectifier.rectification().P2.at<double>(0, 3);
}

}  // namespace

int GridLine::ambiguousSquares() const {
  return static_cast<int>(std::count(ambiguous_square.begin(), ambiguous_square.end(), true));
}

GridLine chooseGridLine(const StereoCalibration& calibration, size_t pair, const StereoRectifier& rectifier) {
  const BoardSpec& board = calibration.board;
  const std::vector<cv::Point2f>& left_corners = calibration.left_mono.image_points[pair];
  auto rectified = [&](int index) {
    return rectifier.rectifiedFromLeft(cv::Point2d(left_corners[static_cast<size_t>(index)]));
  };
  GridLine grid;
  grid.angle_deg = -1;
  for (bool column : {true, false}) {
    GridLine candidate;
    candidate.along_column = column;
    candidate.line = column ? (board.cols - 1) / 2 : (board.rows - 1) / 2;
    candidate.corner_count = column ? board.rows : board.cols;
    const cv::Point2d d = rectified(candidate.cornerIndex(board.cols, candidate.corner_count - 1)) -
                          rectified(candidate.cornerIndex(board.cols, 0));
    candidate.angle_deg = std::atan2(std::abs(d.y), std::abs(d.x)) * 180.0 / CV_PI;
    if (candidate.angle_deg > grid.angle_deg) grid = candidate;
  }
  grid.ambiguous_square.assign(static_cast<size_t>(grid.squares()), false);
  if (grid.angle_deg < kMinLineAngleDeg) {
    grid.excluded = "every grid line is within 45 deg of the scanlines";
    return grid;
  }

  // The depth window from the left camera's own board pose (not the stereo pair).
  const auto board_points = board.objectPointsEigen();
  const Isometry3& camera_from_board = calibration.left_mono.camera_from_board[pair];
  auto depthOf = [&](int index) { return (camera_from_board * board_points[static_cast<size_t>(index)]).z(); };
  const double z_first = depthOf(grid.cornerIndex(board.cols, 0));
  const double z_last = depthOf(grid.cornerIndex(board.cols, grid.corner_count - 1));
  grid.depth = {(1 - kWorkingDistanceTolerance) * std::min(z_first, z_last),
                (1 + kWorkingDistanceTolerance) * std::max(z_first, z_last)};

  // The correspondence matches edges by geometry alone, so on a periodic board a neighbouring
  // grid line is as good a match as the seam's own copy: a square's edge is only measurable
  // when the window's offsets leave out both neighbouring lines (one square away in the image)
  // along it. Both offsets are linear along a square, so its corners decide.
  const double offset_times_depth = offsetTimesDepth(rectifier);
  const double window_near = offset_times_depth / grid.depth.min_mm;
  const double window_far = offset_times_depth / grid.depth.max_mm;
  const double window_low = std::min(window_near, window_far) - kRangeMarginPx;
  const double window_high = std::max(window_near, window_far) + kRangeMarginPx;
  for (int side : {-1, 1}) {
    const int neighbour = grid.line + side;
    if (neighbour < 0 || neighbour >= (grid.along_column ? board.cols : board.rows)) continue;
    const cv::Point2d first = rectified(grid.cornerIndex(board.cols, 0, side));
    const cv::Point2d last = rectified(grid.cornerIndex(board.cols, grid.corner_count - 1, side));
    for (int k = 0; k < grid.corner_count; ++k) {
      const int index = grid.cornerIndex(board.cols, k);
      const cv::Point2d corner = rectified(index);
      const double neighbour_offset =
          offset_times_depth / depthOf(index) + (columnAt(first, last, corner.y) - corner.x);
      if (neighbour_offset < window_low || neighbour_offset > window_high) continue;
      if (k > 0) grid.ambiguous_square[static_cast<size_t>(k - 1)] = true;
      if (k < grid.squares()) grid.ambiguous_square[static_cast<size_t>(k)] = true;
    }
  }
  if (2 * grid.ambiguousSquares() > grid.squares()) {
    grid.excluded = "on more than half the squares a neighbouring grid line lies inside the depth window";
  }
  return grid;
}

std::vector<Eigen::Vector3d> triangulatedLineCorners(const StereoCalibration& calibration, size_t pair,
                                                     const GridLine& grid) {
  const auto corners = triangulateCorners(calibration.rig, calibration.left_mono.image_points[pair],
                                          calibration.right_mono.image_points[pair]);
  std::vector<Eigen::Vector3d> line_corners;
  for (int k = 0; k < grid.corner_count; ++k) {
    line_corners.push_back(corners[static_cast<size_t>(grid.cornerIndex(calibration.board.cols, k))]);
  }
  return line_corners;
}

Line3 fitLine(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::MatrixXd centred(3, static_cast<int>(points.size()));
  for (size_t k = 0; k < points.size(); ++k) centred.col(static_cast<int>(k)) = points[k] - mean;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinU);
  return {mean, svd.matrixU().col(0)};
}

DistanceStats distancesToLine(const std::vector<Eigen::Vector3d>& points, const Line3& line) {
  DistanceStats stats;
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - line.point;
    const double distance = (d - d.dot(line.direction) * line.direction).norm();
    stats.rms += distance * distance;
    stats.max = std::max(stats.max, distance);
  }
  if (!points.empty()) stats.rms = std::sqrt(stats.rms / static_cast<double>(points.size()));
  return stats;
}

double lengthSeenBetween(const Line3& line, const PinholeCamera& left, const cv::Point2d& from, const cv::Point2d& to) {
  // The point of the line nearest to the ray from the camera centre (the origin).
  auto seen = [&](const cv::Point2d& pixel) {
    const Eigen::Vector3d e = left.unproject(Eigen::Vector2d(pixel.x, pixel.y)).normalized();
    const Eigen::Vector3d& d = line.direction;
    const double b = d.dot(e);
    const double s = (b * line.point.dot(e) - line.point.dot(d)) / (1.0 - b * b);
    return Eigen::Vector3d(line.point + s * d);
  };
  return (seen(to) - seen(from)).norm();
}

double expectedDepthSigma(const StereoRectifier& rectifier, double depth) {
  return depth * depth * kMatchSigmaPx / std::abs(offsetTimesDepth(rectifier));
}

}  // namespace seampilot::test
