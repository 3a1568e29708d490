// The seam-to-path workflow (SeamJob, as `seampilot-cli path` runs it) end to end on the real
// OpenCV stereo chessboard pairs, with a grid line of the board (the edge between two columns
// or rows of squares) as the seam. The rig is our stereo calibration of the nine pairs; the
// seams are picked on the rectified left edge image of the default pipeline (gaussian +
// canny) with thin polygons along the line, as an operator would with the area tool: one seam
// per square (no crossing line inside), and the whole line as one seam with the crossing lines
// erased round the inner corners. The path is checked for straightness, for its length between
// the end corners, and against the triangulated corners.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string>
#include <vector>

#include "chessboard_grid_line.h"
#include "opencv_stereo_set.h"
#include "seampilot/core/workflow.h"

namespace seampilot {
namespace {

using test::chooseGridLine;
using test::DistanceStats;
using test::distancesToLine;
using test::expectedDepthSigma;
using test::fitLine;
using test::GridLine;
using test::kAssumedSquareMm;
using test::kBandCornerMarginPx;
using test::kBandHalfWidthPx;
using test::lengthSeenBetween;
using test::Line3;
using test::openCvStereoSet;
using test::triangulatedLineCorners;

// What the test measured on one pair, for the summary.
struct PairFigures {
  std::string name;
  std::string excluded;  // why the pair is not measured (empty: measured)
  int squares = 0;
  double angle_deg = 0;
  double near_depth = 0, far_depth = 0;  // of the two end corners, from the triangulated corners
  double sigma_depth = 0;                // expected depth error at far_depth (expectedDepthSigma)
  double straight_rms = 0, straight_max = 0;
  double corner_line_rms = 0, corner_line_max = 0;
  double length = 0, corner_length = 0;
  double row_coverage = 0;    // share of the seams' rows that give a matched point
  size_t points = 0;          // path points of all squares
  int ambiguous_squares = 0;  // left out: a neighbouring line inside the depth window
  int failed_squares = 0;
  std::string failures;
  // The whole line as one seam.
  double whole_row_coverage = 0, whole_corner_line_max = 0;
  std::string whole_failure;
};

PairFigures measurePair(const StereoCalibration& calibration, size_t pair, const cv::Mat& left, const cv::Mat& right) {
  PairFigures figures;
  figures.name = calibration.pairs[pair].name;
  const BoardSpec& board = calibration.board;
  const std::vector<cv::Point2f>& left_corners = calibration.left_mono.image_points[pair];

  JobRig rig;
  rig.mode = CaptureMode::kStereo;
  rig.stereo = calibration.rig;
  SeamJob job;
  job.pipeline = SeamJob::defaultPipeline();  // explicit: the test depends on these edges
  EXPECT_TRUE(job.setInputs(rig, left, right, figures.name));
  EXPECT_TRUE(job.runPipeline());
  const StereoRectifier& rectifier = *job.inputs().rectifier;
  auto rectified = [&](int index) { return job.viewFromInput(cv::Point2d(left_corners[static_cast<size_t>(index)])); };

  const GridLine grid = chooseGridLine(calibration, pair, rectifier);
  figures.squares = grid.squares();
  figures.angle_deg = grid.angle_deg;
  figures.ambiguous_squares = grid.ambiguousSquares();
  figures.excluded = grid.excluded;
  if (!figures.excluded.empty()) return figures;
  PathParameters parameters;
  parameters.depth = grid.depth;

  // Ground truth: the grid line's corners, triangulated by the same rig.
  const std::vector<Eigen::Vector3d> line_corners = triangulatedLineCorners(calibration, pair, grid);
  const Line3 corner_line = fitLine(line_corners);
  figures.near_depth = std::min(line_corners.front().z(), line_corners.back().z());
  figures.far_depth = std::max(line_corners.front().z(), line_corners.back().z());
  figures.corner_length = (line_corners.back() - line_corners.front()).norm();
  figures.sigma_depth = expectedDepthSigma(rectifier, figures.far_depth);

  // A band along the line from corner `from` to corner `to`, stopping short of both.
  const double margin_px = kBandCornerMarginPx, half_width_px = kBandHalfWidthPx;
  auto band = [&](int from, int to) {
    const cv::Point2d p = rectified(grid.cornerIndex(board.cols, from)),
                      q = rectified(grid.cornerIndex(board.cols, to));
    const cv::Point2d t = (q - p) / cv::norm(q - p), n(-t.y, t.x);
    std::vector<cv::Point> polygon;
    for (const cv::Point2d& v : {p + margin_px * t + half_width_px * n, q - margin_px * t + half_width_px * n,
                                 q - margin_px * t - half_width_px * n, p + margin_px * t - half_width_px * n}) {
      polygon.emplace_back(cvRound(v.x), cvRound(v.y));
    }
    return polygon;
  };
  auto seamRows = [](const std::vector<cv::Point>& pixels) {
    std::set<int> rows;
    for (const auto& p : pixels) rows.insert(p.y);
    return rows.size();
  };
  auto matchedRows = [](const SeamCorrespondence& correspondence) {
    std::set<long> rows;
    for (const auto& polyline : correspondence.polylines)
      for (const auto& m : polyline) rows.insert(std::lround(m.reference.y));
    return rows.size();
  };

  // 1. One seam per square, as the area tool picks them: no crossing line inside, one polarity.
  std::vector<Eigen::Vector3d> positions;
  size_t rows_total = 0, rows_matched = 0;
  for (int k = 0; k + 1 < grid.corner_count; ++k) {
    if (grid.ambiguous_square[static_cast<size_t>(k)]) continue;
    SeamJob square = job;
    EXPECT_TRUE(square.seams().addByPolygon(square.outputs().reference_edges, band(k, k + 1))) << figures.name;
    if (square.seams().empty()) continue;
    rows_total += seamRows(square.seams().seams().front().pixels);
    const Status corresponded = square.correspond(parameters);
    const Status computed = corresponded ? square.computePaths(parameters) : corresponded;
    if (!computed) {
      ++figures.failed_squares;
      figures.failures += " square " + std::to_string(k + 1) + ": " + computed.message();
      continue;
    }
    rows_matched += matchedRows(square.correspondences().front());
    for (const auto& p : square.paths().front().points) positions.push_back(p.position);
  }
  figures.row_coverage = rows_total ? static_cast<double>(rows_matched) / static_cast<double>(rows_total) : 0.0;
  figures.points = positions.size();
  if (positions.size() < 2) return figures;
  const Line3 path_line = fitLine(positions);
  const DistanceStats straightness = distancesToLine(positions, path_line);
  figures.straight_rms = straightness.rms;
  figures.straight_max = straightness.max;
  const DistanceStats against_corners = distancesToLine(positions, corner_line);
  figures.corner_line_rms = against_corners.rms;
  figures.corner_line_max = against_corners.max;
  // The path's length between the end corners, where their viewing rays meet the path's line
  // (the path stops short of them).
  figures.length = lengthSeenBetween(
      path_line, calibration.rig.left, cv::Point2d(left_corners[static_cast<size_t>(grid.cornerIndex(board.cols, 0))]),
      cv::Point2d(left_corners[static_cast<size_t>(grid.cornerIndex(board.cols, grid.corner_count - 1))]));

  // 2. The whole line as one seam (one polygon, the crossing lines erased round the inner
  // corners): what the correspondence keeps of a seam whose step polarity flips at every corner.
  SeamJob whole = job;
  EXPECT_TRUE(whole.seams().addByPolygon(whole.outputs().reference_edges, band(0, grid.corner_count - 1)));
  for (int k = 1; k + 1 < grid.corner_count; ++k) {
    const cv::Point2d c = rectified(grid.cornerIndex(board.cols, k));
    EXPECT_TRUE(whole.seams().erase({cv::Point(cvRound(c.x), cvRound(c.y))}, static_cast<int>(margin_px)));
  }
  if (!whole.seams().empty()) {
    const Status corresponded = whole.correspond(parameters);
    if (corresponded) {
      figures.whole_row_coverage = static_cast<double>(matchedRows(whole.correspondences().front())) /
                                   static_cast<double>(seamRows(whole.seams().seams().front().pixels));
      std::vector<Eigen::Vector3d> dense;
      const auto geometry = whole.geometry(parameters.depth);
      for (const auto& polyline : whole.correspondences().front().polylines) {
        for (const auto& m : polyline) {
          if (auto point = geometry->triangulate(ViewRole::kLeft, m.reference, m.other)) {
            dense.push_back(point->camera_point);
          }
        }
      }
      if (!dense.empty()) figures.whole_corner_line_max = distancesToLine(dense, corner_line).max;
    } else {
      figures.whole_failure = corresponded.message();
    }
  }
  return figures;
}

TEST(ChessboardSeam, BoardEdgeIsStraightAndItsLengthConsistentAcrossThePairs) {
  const auto& set = openCvStereoSet(kAssumedSquareMm);
  ASSERT_EQ(set.views.size(), 9u) << "images missing in " << test::openCvSamplesDir();
  ASSERT_TRUE(set.stereo) << set.stereo.message();
  const StereoCalibration& calibration = *set.stereo;
  for (const auto& skipped : calibration.skipped_pairs) std::printf("[ excluded ] %s\n", skipped.c_str());

  std::vector<PairFigures> measured;
  for (size_t i = 0; i < calibration.pairs.size(); ++i) {
    const auto view = std::find_if(set.views.begin(), set.views.end(),
                                   [&](const StereoView& v) { return v.name == calibration.pairs[i].name; });
    ASSERT_NE(view, set.views.end()) << calibration.pairs[i].name;
    const auto v = static_cast<size_t>(view - set.views.begin());
    const cv::Mat left = cv::imread(set.left_files[v].string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread(set.right_files[v].string(), cv::IMREAD_GRAYSCALE);
    const PairFigures f = measurePair(calibration, i, left, right);
    if (!f.excluded.empty()) {
      std::printf("[ excluded ] %s: %s\n", f.name.c_str(), f.excluded.c_str());
      continue;
    }
    const double sq = kAssumedSquareMm;
    std::printf(
        "[ %s ] %d squares at %.1f deg, depth %.2f..%.2f sq (sigma_Z %.4f sq), %zu points, rows matched %.0f %%, "
        "ambiguous squares %d, failed squares %d%s\n"
        "    straightness RMS %.4f max %.4f sq; to the corners' line RMS %.4f max %.4f sq; length %.4f sq (corners "
        "%.4f)\n    whole line as one seam: rows matched %.0f %%, max to the corners' line %.4f sq %s\n",
        f.name.c_str(), f.squares, f.angle_deg, f.near_depth / sq, f.far_depth / sq, f.sigma_depth / sq, f.points,
        100 * f.row_coverage, f.ambiguous_squares, f.failed_squares, f.failures.c_str(), f.straight_rms / sq,
        f.straight_max / sq, f.corner_line_rms / sq, f.corner_line_max / sq, f.length / sq, f.corner_length / sq,
        100 * f.whole_row_coverage, f.whole_corner_line_max / sq, f.whole_failure.c_str());
    measured.push_back(f);

    // Tolerances from the expected errors, not from the results: sigma_Z per point; the corners
    // are triangulated with an error of the same size, so a difference of the two has sqrt(2)
    // sigma_Z; a length between two points of the line, sqrt(2) sigma_Z at most (all depth error
    // along the line). 3 sigma for RMS-like figures, 4 sigma for the maximum over hundreds.
    const double sigma = f.sigma_depth;
    EXPECT_EQ(f.failed_squares, 0) << f.name << ":" << f.failures;
    // Every row of a steep square edge has a unique match; the rows at a seam's ends may go.
    EXPECT_GE(f.row_coverage, 0.95) << f.name;
    EXPECT_LE(f.straight_rms, sigma) << f.name;
    EXPECT_LE(f.straight_max, 4 * sigma) << f.name;
    EXPECT_LE(f.corner_line_rms, std::sqrt(2.0) * sigma) << f.name;
    EXPECT_LE(f.corner_line_max, 4 * std::sqrt(2.0) * sigma) << f.name;
    EXPECT_NEAR(f.length, f.squares * kAssumedSquareMm, 3 * std::sqrt(2.0) * sigma) << f.name;
    EXPECT_NEAR(f.length, f.corner_length, 3 * std::sqrt(2.0) * sigma) << f.name;
    // The whole line as one seam loses rows (see the summary), but what it keeps is on the line
    // (where no neighbouring line is inside the window: the whole line has no squares to skip).
    if (f.whole_row_coverage > 0 && f.ambiguous_squares == 0) {
      EXPECT_LE(f.whole_corner_line_max, 4 * std::sqrt(2.0) * sigma) << f.name;
    }
  }

  // Enough pairs for the spread to mean something: the exclusion rules leave 7 of 9 today.
  ASSERT_GE(measured.size(), 5u);
  double low = std::numeric_limits<double>::infinity(), high = -low, sum = 0, sum_sq = 0, widest_sigma = 0;
  size_t whole_failed = 0;
  double whole_rows = 0;
  for (const auto& f : measured) {
    const double per_square = f.length / f.squares;
    low = std::min(low, per_square);
    high = std::max(high, per_square);
    sum += per_square;
    sum_sq += per_square * per_square;
    widest_sigma = std::max(widest_sigma, std::sqrt(2.0) * f.sigma_depth / f.squares);
    whole_failed += f.whole_failure.empty() ? 0 : 1;
    whole_rows += f.whole_row_coverage / static_cast<double>(measured.size());
  }
  const double count = static_cast<double>(measured.size()), mean = sum / count;
  const double deviation = std::sqrt(std::max(0.0, sum_sq / count - mean * mean));
  std::printf(
      "[ summary ] %zu pairs: length per square %.4f sq (mean), spread %.4f sq (max - min), SD %.4f sq; the whole "
      "line as one seam: %.0f %% of the rows matched on average, no correspondence on %zu pairs\n",
      measured.size(), mean / kAssumedSquareMm, (high - low) / kAssumedSquareMm, deviation / kAssumedSquareMm,
      100 * whole_rows, whole_failed);
  // Each pair within 3 sigma of the truth: the spread within twice that.
  EXPECT_LE(high - low, 6 * widest_sigma);
}

}  // namespace
}  // namespace seampilot
