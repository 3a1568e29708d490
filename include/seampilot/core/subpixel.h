// Sub-pixel position of a seam where it crosses a scanline (or a column), measured on
// the grey image: the accuracy of the whole path depends on it (a 0.1 px disparity error
// is ~0.2 mm of depth at 400 mm with a_u = 1000 px, b = 80 mm).
//
// The profile is smoothed with a Gaussian (sigma 1 px). A step edge is the peak of the
// gradient magnitude, located by a Gaussian (log-parabola) fit, exact for the Gaussian-
// shaped peak a smoothed anti-aliased step makes. A dark or bright line is the midpoint of
// its two flanks (the falling and the rising gradient peaks, each by the same fit): the
// flanks' biases mirror each other and cancel, whatever the line's width. A line too
// thin to show two flanks falls back to a parabola through the smoothed extremum.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace seampilot {

enum class SeamProfile { kAuto, kDarkLine, kBrightLine, kStep };

const char* seamProfileName(SeamProfile profile);

struct SubpixelOptions {
  int half_window = 6;  // px searched on either side of the starting position
};

// A feature found on a profile: where, and how strong. The strength is the smoothed
// gradient's peak (grey levels per px): a step's at its edge, a line's at its weaker flank.
struct SubpixelCrossing {
  double position = 0;
  double strength = 0;
};

// Position along row v (a column, in px) of the feature near u0, or empty when there is
// none in the window (or the window leaves the image). `profile` must be resolved (not
// Auto).
std::optional<double> refineAlongRow(const cv::Mat& grey, int v, double u0, SeamProfile profile,
                                     const SubpixelOptions& options = {});
// The same along column u (returns a row).
std::optional<double> refineAlongColumn(const cv::Mat& grey, int u, double v0, SeamProfile profile,
                                        const SubpixelOptions& options = {});
// The same with the feature's strength.
std::optional<SubpixelCrossing> measureAlongRow(const cv::Mat& grey, int v, double u0, SeamProfile profile,
                                                const SubpixelOptions& options = {});
std::optional<SubpixelCrossing> measureAlongColumn(const cv::Mat& grey, int u, double v0, SeamProfile profile,
                                                   const SubpixelOptions& options = {});

// The seam's profile type by majority over its pixels (rows through each pixel).
SeamProfile classifySeamProfile(const cv::Mat& grey, const std::vector<cv::Point>& pixels,
                                const SubpixelOptions& options = {});

}  // namespace seampilot
