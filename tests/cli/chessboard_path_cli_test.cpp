// seampilot-cli end to end on the real OpenCV stereo chessboard pairs: `calibrate stereo` writes
// the rig, `path --area ...` follows a grid line of the board (one --area per square, in input
// pixels), and the written path is checked against the corners triangulated by the same
// calibration (tests/core/chessboard_seam_test.cpp runs the same seams through SeamJob and
// explains the choices; tests/core/chessboard_grid_line.h holds them).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "core/chessboard_grid_line.h"
#include "core/opencv_stereo_set.h"
#include "seampilot/core/rig_io.h"
#include "test_support.h"

namespace seampilot {
namespace {

using test::kAssumedSquareMm;

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}

// Positions of a txt path file (x y z yaw pitch roll a line, every seam one after the other).
std::vector<Eigen::Vector3d> readTextPositions(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<Eigen::Vector3d> positions;
  double x, y, z, yaw, pitch, roll;
  while (in >> x >> y >> z >> yaw >> pitch >> roll) positions.emplace_back(x, y, z);
  return positions;
}

// --area X,Y,W,H round the stretch of the grid line from corner k to k + 1 (input pixels),
// stopping short of both corners; widened across the (steep) line only.
std::string squareArea(const cv::Point2d& from, const cv::Point2d& to) {
  const cv::Point2d t = (to - from) / cv::norm(to - from);
  const cv::Point2d p = from + test::kBandCornerMarginPx * t, q = to - test::kBandCornerMarginPx * t;
  const double x = std::floor(std::min(p.x, q.x) - test::kBandHalfWidthPx);
  const double y = std::floor(std::min(p.y, q.y));
  const double w = std::ceil(std::max(p.x, q.x) + test::kBandHalfWidthPx) - x;
  const double h = std::ceil(std::max(p.y, q.y)) - y;
  char text[64];
  std::snprintf(text, sizeof(text), "%.0f,%.0f,%.0f,%.0f", x, y, w, h);
  return text;
}

TEST(ChessboardPathCli, GridLineFromTheCalibratedRigIsOnTheTriangulatedCorners) {
  const auto& set = test::openCvStereoSet(kAssumedSquareMm);
  ASSERT_EQ(set.views.size(), 9u) << "images missing in " << test::openCvSamplesDir();
  ASSERT_TRUE(set.stereo) << set.stereo.message();
  const StereoCalibration& calibration = *set.stereo;

  const auto rig_dir = test::tempDir() / "rig";
  const std::string samples = test::openCvSamplesDir().string();
  const auto calibrated =
      test::runCli({"calibrate", "stereo", "--left", samples + "/left*.jpg", "--right", samples + "/right*.jpg",
                    "--board", "chessboard:9x6:" + number(kAssumedSquareMm), "--out", rig_dir.string()});
  ASSERT_EQ(calibrated.code, 0) << calibrated.err;
  auto rig = readStereoRig(rig_dir);
  ASSERT_TRUE(rig) << rig.message();
  const StereoRectifier rectifier(calibration.rig);

  size_t measured = 0;
  for (size_t i = 0; i < calibration.pairs.size(); ++i) {
    const std::string& name = calibration.pairs[i].name;
    const auto view =
        std::find_if(set.views.begin(), set.views.end(), [&](const StereoView& v) { return v.name == name; });
    ASSERT_NE(view, set.views.end()) << name;
    const auto v = static_cast<size_t>(view - set.views.begin());
    const test::GridLine grid = test::chooseGridLine(calibration, i, rectifier);
    if (!grid.excluded.empty()) {
      std::printf("[ excluded ] %s: %s\n", name.c_str(), grid.excluded.c_str());
      continue;
    }
    const std::vector<cv::Point2f>& left_corners = calibration.left_mono.image_points[i];
    auto corner = [&](int k) {
      return cv::Point2d(left_corners[static_cast<size_t>(grid.cornerIndex(calibration.board.cols, k))]);
    };
    const auto out = test::tempDir() / ("path" + std::to_string(i) + ".txt");
    std::vector<std::string> args{"path",
                                  "--rig",
                                  rig_dir.string(),
                                  "--left",
                                  set.left_files[v].string(),
                                  "--right",
                                  set.right_files[v].string(),
                                  "--min-depth",
                                  number(grid.depth.min_mm),
                                  "--max-depth",
                                  number(grid.depth.max_mm),
                                  "--points",
                                  "20",
                                  "--out",
                                  out.string()};
    for (int k = 0; k < grid.squares(); ++k) {
      if (grid.ambiguous_square[static_cast<size_t>(k)]) continue;
      args.push_back("--area");
      args.push_back(squareArea(corner(k), corner(k + 1)));
    }
    std::string command = "seampilot-cli";
    for (const auto& arg : args) command += " " + arg;
    std::printf("%s\n", command.c_str());
    const auto run = test::runCli(args);
    EXPECT_EQ(run.code, 0) << name << ": " << run.err;
    if (run.code != 0) continue;
    const auto positions = readTextPositions(out);
    ASSERT_GE(positions.size(), 20u) << name;

    const auto line_corners = test::triangulatedLineCorners(calibration, i, grid);
    const double far_depth = std::max(line_corners.front().z(), line_corners.back().z());
    const double sigma = test::expectedDepthSigma(rectifier, far_depth);
    const test::Line3 path_line = test::fitLine(positions);
    const auto straightness = test::distancesToLine(positions, path_line);
    const auto against_corners = test::distancesToLine(positions, test::fitLine(line_corners));
    const double length = test::lengthSeenBetween(path_line, rig->left, corner(0), corner(grid.corner_count - 1));
    const double sq = kAssumedSquareMm;
    std::printf(
        "[ %s ] %d of %d squares, %zu points: straightness RMS %.4f max %.4f sq; to the corners' line RMS %.4f max "
        "%.4f sq; length %.4f sq (sigma_Z %.4f sq)\n",
        name.c_str(), grid.squares() - grid.ambiguousSquares(), grid.squares(), positions.size(), straightness.rms / sq,
        straightness.max / sq, against_corners.rms / sq, against_corners.max / sq, length / sq, sigma / sq);
    // The tolerances of the core test (chessboard_seam_test.cpp says why).
    EXPECT_LE(straightness.rms, sigma) << name;
    EXPECT_LE(straightness.max, 4 * sigma) << name;
    EXPECT_LE(against_corners.rms, std::sqrt(2.0) * sigma) << name;
    EXPECT_LE(against_corners.max, 4 * std::sqrt(2.0) * sigma) << name;
    EXPECT_NEAR(length, grid.squares() * kAssumedSquareMm, 3 * std::sqrt(2.0) * sigma) << name;
    ++measured;
  }
  EXPECT_GE(measured, 5u);  // the core test's rules leave 7 of 9
}

}  // namespace
}  // namespace seampilot
