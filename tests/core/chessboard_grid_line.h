// A chessboard grid line as a seam on the real OpenCV stereo pairs (opencv_stereo_set.h): which
// line, the depth window an operator would give, which of its squares a neighbouring line makes
// ambiguous, and the 3D measures of a path along it. Shared by the core (SeamJob) and CLI tests.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seampilot/core/calibration.h"
#include "seampilot/core/correspondence.h"
#include "seampilot/core/rectification.h"

namespace seampilot::test {

// The square size of the set is not recorded; 25 mm (a common print) lets the product's
// mm-scaled limits (a seam of at least 1 mm, the 2 mm tangent) act at their intended scale.
inline constexpr double kAssumedSquareMm = 25.0;
// A working distance known to +-10 %, as an operator gives --min-depth / --max-depth.
inline constexpr double kWorkingDistanceTolerance = 0.10;
// The correspondence widens the disparity range by 3 px (correspondSeam).
inline constexpr double kRangeMarginPx = 3.0;
// Pixel error of a match, for the tolerances: the average epipolar error of OpenCV's own
// calibration of the set (README, 0.45 px); ours reaches 0.15 px, the edge's sub-pixel
// position adds its own error.
inline constexpr double kMatchSigmaPx = 0.45;
// Lines closer to the scanlines than this are excluded: a row error then moves the match by
// more than 1 / tan(45 deg) = 1 times itself.
inline constexpr double kMinLineAngleDeg = 45.0;
// Seam bands: half width, and how far short of the corners they stop (a junction disturbs the
// edges for about the reach of the blur and the Sobel kernel, 4 px).
inline constexpr double kBandHalfWidthPx = 3.0;
inline constexpr double kBandCornerMarginPx = 6.0;

struct GridLine {
  bool along_column = true;  // corners (k, line) for k = 0..rows-1, else (line, k)
  int line = 0;
  int corner_count = 0;
  double angle_deg = 0;                // from the rectified scanlines
  DepthRange depth;                    // the window: +-kWorkingDistanceTolerance about the left camera's board pose
  std::vector<bool> ambiguous_square;  // a neighbouring line's offset inside the window at a corner
  std::string excluded;                // why the pair is not measured (empty: measured)

  [[nodiscard]] int squares() const { return corner_count - 1; }
  [[nodiscard]] int ambiguousSquares() const;
  // Row-major corner index of corner k along the line, on the line `offset` lines over.
  [[nodiscard]] int cornerIndex(int cols, int k, int offset = 0) const {
    return along_column ? k * cols + line + offset : (line + offset) * cols + k;
  }
};

// The middle line of the grid family steeper in the rectified image, for used pair `pair` of
// the calibration, with its depth window and ambiguous squares. Excluded when the line is
// within kMinLineAngleDeg of the scanlines or more than half its squares are ambiguous.
GridLine chooseGridLine(const StereoCalibration& calibration, size_t pair, const StereoRectifier& rectifier);

// The line's corners triangulated by the calibration's rig (left camera frame): ground truth.
std::vector<Eigen::Vector3d> triangulatedLineCorners(const StereoCalibration& calibration, size_t pair,
                                                     const GridLine& grid);

struct Line3 {
  Eigen::Vector3d point, direction;  // direction unit
};
Line3 fitLine(const std::vector<Eigen::Vector3d>& points);  // least squares (SVD)

struct DistanceStats {
  double rms = 0, max = 0;
};
DistanceStats distancesToLine(const std::vector<Eigen::Vector3d>& points, const Line3& line);

// Distance between the points of `line` seen at two pixels of the (raw) left image: where the
// pixels' viewing rays pass nearest to it. The length of a path between two corners it stops
// short of.
double lengthSeenBetween(const Line3& line, const PinholeCamera& left, const cv::Point2d& from, const cv::Point2d& to);

// Expected depth error sigma_Z = Z^2 sigma_d / (f B) at depth z for kMatchSigmaPx.
double expectedDepthSigma(const StereoRectifier& rectifier, double depth);

}  // namespace seampilot::test
