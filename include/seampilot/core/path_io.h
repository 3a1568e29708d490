// Path outputs (docs/file-formats.md, "Path outputs"):
//  - txt: the legacy file of seed 000, one point a line: x y z yaw pitch roll (mm, degrees);
//  - csv: one point a row with the seam, residual and sigma, and the pixels;
//  - json: {"frame": ..., "seams": [{"id", "color": "#rrggbb", "length_mm", "points": [...]}]};
//  - the correspondence file of seed 000 §2.2: per matched pixel, the seam's colour, its
//    positions in both views and the disparity;
//  - an overlay PNG and a 3D plot PNG (OpenCV drawing; no Qt in the core).
// Seams appear in the order they were picked. Every file is written atomically.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "seampilot/core/correspondence.h"
#include "seampilot/core/weld_path.h"

namespace seampilot {

enum class PathFormat { kText, kCsv, kJson };
Result<PathFormat> pathFormatFromString(const std::string& name);  // "txt", "csv", "json"

// Appends `value` with `decimals` digits after the point, character for character what
// std::to_chars(value, std::chars_format::fixed, decimals) writes (printf's "%.*f"); "nan",
// "inf" or "-inf" for non-finite values.
void appendFixed(std::string& out, double value, int decimals);

std::string formatPathText(const std::vector<SeamPath>& paths);
std::string formatPathCsv(const std::vector<SeamPath>& paths);
std::string formatPathJson(const std::vector<SeamPath>& paths);
Status writePathFile(const std::filesystem::path& file, const std::vector<SeamPath>& paths, PathFormat format);

struct SeamMatches {
  int seam_id = 0;
  std::string colour;
  const SeamCorrespondence* correspondence = nullptr;
};
// "# seam colour role u_ref v_ref u_other v_other disparity_px confidence interpolated".
std::string formatCorrespondence(const std::vector<SeamMatches>& seams);

// Edges in grey, each seam's pixels and its copy in its colour, path points as circles.
cv::Mat renderPathOverlay(const cv::Mat& edges, const std::vector<SeamMatches>& seams,
                          const std::vector<SeamPath>& paths);
// A 3D view of the paths (orthographic, from above-front), axes and a scale bar.
cv::Mat renderPath3d(const std::vector<SeamPath>& paths, cv::Size size = {800, 600});
// Writes a PNG atomically; the error names the file.
Status writePng(const std::filesystem::path& file, const cv::Mat& image);

// "#rrggbb" from an OpenCV BGR colour, and back (the error names the text).
std::string colourHex(const cv::Scalar& bgr);
Result<cv::Scalar> colourFromHex(const std::string& hex);

}  // namespace seampilot
