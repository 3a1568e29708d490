// Calibration targets (docs/calibration.md): board specifications as the CLI spells them,
// their 3D points, detection with sub-pixel refinement, and a renderer for synthetic views.
//
//   chessboard:COLSxROWS:SQUARE_MM          COLS x ROWS inner corners
//   circles:COLSxROWS:SPACING_MM            symmetric circle grid, COLS x ROWS circles
//   acircles:COLSxROWS:SPACING_MM           asymmetric circle grid (OpenCV's layout)
//   charuco:COLSxROWS:SQUARE_MM[:MARKER_MM[:DICT]]
//                                           COLS x ROWS inner (chessboard) corners, so the board
//                                           has (COLS + 1) x (ROWS + 1) squares; MARKER_MM
//                                           defaults to 0.75 SQUARE_MM, DICT (DICT_4X4_50,
//                                           5X5_100, APRILTAG_36h11, ...) to the smallest
//                                           DICT_4X4_* holding the board's markers (their ids
//                                           0.. are the same in all four)
//
// ChArUco: cv::aruco::detectMarkers, refineDetectedMarkers with the board layout,
// interpolateCornersCharuco (local homographies + cornerSubPix), then cornerSubPix again with
// a window kept inside the marker-free part round each corner. A view is usable from
// kMinPartialBoardPoints corners not all on one line: occluded or cut-off boards count.
//
// Chessboard corners: cv::findChessboardCorners (cv::findChessboardCornersSB when that
// fails), cv::cornerSubPix with a window scaled to the local square size, then a
// point-symmetry refinement: an X-corner seen through any locally affine view (perspective,
// lens distortion, blur with a symmetric PSF) is point-symmetric about the corner, so the
// corner is where sum w(d) (I(c + d) - I(c - d))^2 is smallest (Gauss-Newton on c). On the
// OpenCV stereo set this takes per-camera RMS from 0.45 / 0.51 px (cornerSubPix 23 x 23) to
// 0.16 / 0.15 px (docs/calibration.md has the sweep).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/pinhole.h"
#include "seampilot/core/transform.h"

namespace seampilot {

enum class BoardKind { kChessboard, kCircles, kAsymmetricCircles, kCharuco };

struct BoardSpec {
  BoardKind kind = BoardKind::kChessboard;
  int cols = 9;  // inner corners (chessboard, ChArUco) or circles per row
  int rows = 6;
  double square_mm = 25.0;  // square side, or circle spacing
  double marker_mm = 0.0;   // ChArUco marker side
  std::string dictionary;   // ChArUco: OpenCV predefined dictionary name, "DICT_4X4_50"

  [[nodiscard]] std::string toString() const;  // the spec as parseBoardSpec reads it
  [[nodiscard]] int pointCount() const { return cols * rows; }
  // Board frame: z = 0 plane, x along a row, y along a column, mm; row-major order, the
  // order of BoardDetection::image_points.
  [[nodiscard]] std::vector<cv::Point3f> objectPoints() const;
  [[nodiscard]] std::vector<Eigen::Vector3d> objectPointsEigen() const;
  // The board points a detection holds, in its order (all of objectPoints(), or the ones
  // BoardDetection::point_ids names).
  [[nodiscard]] std::vector<cv::Point3f> objectPointsOf(const std::vector<int>& point_ids) const;
  [[nodiscard]] int charucoMarkerCount() const { return ((cols + 1) * (rows + 1)) / 2; }
  // Width and height of the point grid, mm (the "board size" of accuracy figures).
  [[nodiscard]] double gridWidthMm() const;
  [[nodiscard]] double gridHeightMm() const;
};

// Fewest points of a partial (ChArUco) detection; they must not lie on one line.
inline constexpr int kMinPartialBoardPoints = 6;
// True when the points (z = 0 board points) lie on one line, or there are fewer than 3.
bool boardPointsCollinear(const std::vector<cv::Point3f>& points);

// "chessboard:9x6:25" and the others above; the error names the part that is wrong and the
// whole value ("board 'chessboard:9x:25': ROWS missing ...").
Result<BoardSpec> parseBoardSpec(const std::string& text);

struct BoardDetectionOptions {
  bool symmetry_refinement = true;  // the point-symmetry step (chessboards)
  // Radius of the symmetry window as a fraction of the distance to the nearest neighbouring
  // corner; 0.5 was best on the OpenCV set (0.3: 0.163 px, 0.5: 0.160, 0.7: 0.156 but
  // worse epipolar error). Clamped to [3, 15] px.
  double window_fraction = 0.5;
  double blur_sigma_px = 0.7;    // Gaussian pre-blur for the symmetry step (JPEG blocking)
  bool try_sector_based = true;  // fall back to findChessboardCornersSB
};

struct BoardDetection {
  bool found = false;
  cv::Size image_size;
  std::vector<cv::Point2f> image_points;  // BoardSpec::objectPoints() order when found
  // ChArUco: the objectPoints() index (row-major corner id) of each image point, ascending;
  // empty: image_points holds every board point in objectPoints() order.
  std::vector<int> point_ids;
  int markers_found = 0;  // ChArUco markers decoded
  std::string method;     // which detector found it ("classic", "sector-based", "charuco", ...)
  // Canonical orientation for chessboards: when COLS + ROWS is odd (the grid's two end squares
  // differ in colour), the square between corners 0, 1, COLS, COLS + 1 is the dark one (so is
  // the square outside corner 0); else corner 0 is left of the last. So two cameras of a rig
  // number the corners alike.
};

// An error only for an unusable image (empty, not 8- or 16-bit grey or BGR) or an invalid
// spec; a board that is not there (ChArUco: fewer than kMinPartialBoardPoints corners, or all
// on one line) gives found = false.
Result<BoardDetection> detectBoard(const cv::Mat& image, const BoardSpec& spec,
                                   const BoardDetectionOptions& options = {});

// The point-symmetry refinement alone (chessboard X-corners), in place. `grey` is CV_8U.
// Points whose refinement fails (window off the image, no minimum, moved further than half
// the window) keep their input value. `neighbour_distance_px` per point sets the window.
void refineCornersBySymmetry(const cv::Mat& grey, std::vector<cv::Point2f>& corners,
                             const std::vector<double>& neighbour_distance_px, const BoardDetectionOptions& options);

// Nearest-neighbour distance of each grid point (cols x rows, row-major) to its 4-neighbours.
std::vector<double> gridNeighbourDistances(const std::vector<cv::Point2f>& points, int cols, int rows);

// Synthetic view of a chessboard (tests, PSVS and hand-eye simulations): white paper with a
// margin of one square, dark squares, background `background`; S x S supersampling, exact
// ray-plane intersection per sample; distortion through PinholeCamera::undistort. CV_32F.
struct BoardRenderOptions {
  int supersample = 4;
  double dark = 40.0;
  double light = 210.0;
  double background = 90.0;
};
cv::Mat renderChessboard(const BoardSpec& spec, const PinholeCamera& camera, const Isometry3& camera_from_board,
                         const BoardRenderOptions& options = {});

// Synthetic view of a ChArUco board: cv::aruco::CharucoBoard::draw (100 px per square) mapped
// onto the board plane, seen like renderChessboard (margin, supersampling, distortion, levels).
// Corner k of objectPoints() is OpenCV's ChArUco corner id k.
cv::Mat renderCharucoBoard(const BoardSpec& spec, const PinholeCamera& camera, const Isometry3& camera_from_board,
                           const BoardRenderOptions& options = {});

}  // namespace seampilot
