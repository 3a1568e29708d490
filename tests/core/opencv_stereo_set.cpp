#include "opencv_stereo_set.h"

#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

namespace seampilot::test {
namespace {

OpenCvStereoSet loadOpenCvStereoSet(double square_mm) {
  OpenCvStereoSet s;
  s.board = parseBoardSpec("chessboard:9x6:1").value();
  s.board.square_mm = square_mm;
  const auto dir = openCvSamplesDir();
  for (int i = 1; i <= 9; ++i) {
    char left_name[32], right_name[32];
    std::snprintf(left_name, sizeof(left_name), "left%02d.jpg", i);
    std::snprintf(right_name, sizeof(right_name), "right%02d.jpg", i);
    const cv::Mat left = cv::imread((dir / left_name).string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread((dir / right_name).string(), cv::IMREAD_GRAYSCALE);
    if (left.empty() || right.empty()) continue;
    s.views.push_back({std::string(left_name) + " | " + right_name, detectBoard(left, s.board).value(),
                       detectBoard(right, s.board).value()});
    s.left_files.push_back(dir / left_name);
    s.right_files.push_back(dir / right_name);
  }
  s.stereo = calibrateStereo(s.board, s.views);
  return s;
}

}  // namespace

std::filesystem::path openCvSamplesDir() {
  return sharedDataDir() / "opencv-samples";
}

const OpenCvStereoSet& openCvStereoSet(double square_mm) {
  static std::map<double, OpenCvStereoSet> sets;
  auto it = sets.find(square_mm);
  if (it == sets.end()) it = sets.emplace(square_mm, loadOpenCvStereoSet(square_mm)).first;
  return it->second;
}

}  // namespace seampilot::test
