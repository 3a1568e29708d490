// The real OpenCV stereo chessboard set of ../shared/data/opencv-samples (left01..09.jpg,
// right01..09.jpg), detected and stereo-calibrated once per test binary, for the calibration
// tests and the tests that run the seam-to-path workflow on these real pairs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "seampilot/core/calibration.h"

namespace seampilot::test {

struct OpenCvStereoSet {
  BoardSpec board;  // chessboard:9x6:SQUARE; the physical size is not recorded
  std::vector<StereoView> views;
  std::vector<std::filesystem::path> left_files, right_files;  // per view, same order
  Result<StereoCalibration> stereo = Status::error("not run");
};

// Detection and calibration on the first call for a square size (~1 s); pairs whose images
// are missing are left out (the tests check that all nine are there). square_mm = 1 works in
// square units; a test that runs mm-scaled product code states the size it assumes.
const OpenCvStereoSet& openCvStereoSet(double square_mm = 1.0);

std::filesystem::path openCvSamplesDir();

}  // namespace seampilot::test
