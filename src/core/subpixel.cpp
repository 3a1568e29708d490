#include "seampilot/core/subpixel.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "rounding.h"
#include "seampilot/core/error.h"

namespace seampilot {
namespace {

constexpr int kMaxWindow = 32;
constexpr int kMargin = 4;  // smoothing support on each side
// Gaussian sigma = 1 px, radius 3.
constexpr std::array<float, 7> kGauss = {0.00443305f, 0.05400558f, 0.24203623f, 0.39905028f,
                                         0.24203623f, 0.05400558f, 0.00443305f};

struct Profile {
  int start = 0;  // image coordinate of sample 0 of `smoothed`
  int count = 0;
  std::array<float, 2 * kMaxWindow + 1> smoothed;  // the first `count` are set by sampleProfile
};

// Samples a line of the image (row or column) around `centre`, smoothed. False when the
// window plus its margin leaves the image.
template <bool kAlongRow>
bool sampleProfile(const cv::Mat& grey, int fixed, int centre, int half_window, Profile& profile) {
  const int length = kAlongRow ? grey.cols : grey.rows;
  const int limit = kAlongRow ? grey.rows : grey.cols;
  if (fixed < 0 || fixed >= limit) return false;
  const int first = centre - half_window - kMargin, last = centre + half_window + kMargin;
  if (first < 0 || last >= length) return false;
  std::array<float, 2 * kMaxWindow + 1 + 2 * kMargin> raw;  // the first raw_count are set below
  const int raw_count = last - first + 1;
  // The samples are one element apart along a row, one row step apart along a column.
  const auto stride = static_cast<ptrdiff_t>(kAlongRow ? 1 : grey.step1());
  if (grey.depth() == CV_8U) {
    const uchar* sample = kAlongRow ? grey.ptr<uchar>(fixed) + first : grey.ptr<uchar>(first) + fixed;
    for (int i = 0; i < raw_count; ++i, sample += stride) raw[static_cast<size_t>(i)] = *sample;
  } else {
    const float* sample = kAlongRow ? grey.ptr<float>(fixed) + first : grey.ptr<float>(first) + fixed;
    for (int i = 0; i < raw_count; ++i, sample += stride) raw[static_cast<size_t>(i)] = *sample;
  }
  profile.start = centre - half_window - 1;
  profile.count = 2 * half_window + 3;  // one extra sample each side for the gradient
  for (int i = 0; i < profile.count; ++i) {
    float sum = 0;
    const int base = i + kMargin - 1 - 3 + 0;  // raw index of this sample minus 3
    for (int k = 0; k < 7; ++k) sum += kGauss[static_cast<size_t>(k)] * raw[static_cast<size_t>(base + k)];
    profile.smoothed[static_cast<size_t>(i)] = sum;
  }
  return true;
}

// Peak offset in (-0.5, 0.5) of three positive samples by a Gaussian fit (parabola of logs).
double gaussianPeakOffset(double left, double centre, double right) {
  if (left <= 0 || centre <= 0 || right <= 0) {
    // A neighbour outside the searched range may be higher than `centre`: keep the peak
    // within half a sample, as the log branch does.
    const double denominator = left - 2 * centre + right;
    return denominator >= 0 ? 0.0 : std::clamp(0.5 * (left - right) / denominator, -0.5, 0.5);
  }
  // log l - 2 log c + log r and log l - log r, with two logarithms instead of three.
  const double denominator = std::log((left / centre) * (right / centre));
  if (denominator >= 0) return 0.0;
  return std::clamp(0.5 * std::log(left / right) / denominator, -0.5, 0.5);
}

// Sub-pixel extremum of sign * gradient over the window's interior, as an image coordinate.
std::optional<double> gradientPeak(const Profile& profile, double sign, int from, int to) {
  // gradient[i] between smoothed[i-1] and smoothed[i+1], centred on sample i.
  int best = -1;
  double best_value = 0;
  for (int i = std::max(from, 2); i <= std::min(to, profile.count - 3); ++i) {
    const double g =
        sign * (profile.smoothed[static_cast<size_t>(i + 1)] - profile.smoothed[static_cast<size_t>(i - 1)]);
    if (g > best_value) {
      best_value = g;
      best = i;
    }
  }
  if (best < 0) return std::nullopt;
  auto gradient_at = [&](int i) {
    return sign * (profile.smoothed[static_cast<size_t>(i + 1)] - profile.smoothed[static_cast<size_t>(i - 1)]);
  };
  const double offset = gaussianPeakOffset(gradient_at(best - 1), best_value, gradient_at(best + 1));
  return profile.start + best + offset;
}

std::optional<SubpixelCrossing> refineProfile(const Profile& profile, int centre_index, SeamProfile kind) {
  constexpr double kMinContrast = 2.0;  // grey levels per px: below it there is no feature
  if (kind == SeamProfile::kStep) {
    // The strongest gradient of either sign.
    auto rising = gradientPeak(profile, +1, 1, profile.count - 2);
    auto falling = gradientPeak(profile, -1, 1, profile.count - 2);
    auto strength = [&](std::optional<double> at, double sign) {
      if (!at) return 0.0;
      const int i = static_cast<int>(detail::roundToLong(*at)) - profile.start;
      return sign * (profile.smoothed[static_cast<size_t>(i + 1)] - profile.smoothed[static_cast<size_t>(i - 1)]);
    };
    const double rise = strength(rising, +1), fall = strength(falling, -1);
    if (std::max(rise, fall) < kMinContrast) return std::nullopt;
    // Gradients are differences over two samples: halved to grey levels per px.
    return rise >= fall ? SubpixelCrossing{*rising, rise / 2} : SubpixelCrossing{*falling, fall / 2};
  }
  const double sign = kind == SeamProfile::kDarkLine ? 1.0 : -1.0;  // sign * (value - background) < 0 in the line
  // Extremum of the line (minimum of sign * value).
  int extreme = -1;
  double extreme_value = 0;
  for (int i = 1; i < profile.count - 1; ++i) {
    const double value = sign * profile.smoothed[static_cast<size_t>(i)];
    if (extreme < 0 || value < extreme_value) {
      extreme = i;
      extreme_value = value;
    }
  }
  (void)centre_index;
  // Flanks: falling into the line on the left, rising out of it on the right.
  auto left_flank = gradientPeak(profile, -sign, 1, extreme);
  auto right_flank = gradientPeak(profile, +sign, extreme, profile.count - 2);
  auto flank_strength = [&](const std::optional<double>& at, double s) {
    if (!at) return 0.0;
    const int i = static_cast<int>(detail::roundToLong(*at)) - profile.start;
    if (i < 1 || i > profile.count - 2) return 0.0;
    return s * (profile.smoothed[static_cast<size_t>(i + 1)] - profile.smoothed[static_cast<size_t>(i - 1)]);
  };
  const double left_strength = flank_strength(left_flank, -sign), right_strength = flank_strength(right_flank, +sign);
  if (left_strength < kMinContrast || right_strength < kMinContrast) return std::nullopt;
  // Both flanks must be of comparable strength, else this is a step, not a line.
  if (std::min(left_strength, right_strength) < 0.35 * std::max(left_strength, right_strength)) return std::nullopt;
  const double strength = std::min(left_strength, right_strength) / 2;
  if (*right_flank - *left_flank >= 2.0) return SubpixelCrossing{0.5 * (*left_flank + *right_flank), strength};
  // Too thin for two flanks: parabola through the extremum.
  if (extreme < 1 || extreme > profile.count - 2) return std::nullopt;
  const double a = profile.smoothed[static_cast<size_t>(extreme - 1)],
               b = profile.smoothed[static_cast<size_t>(extreme)],
               c = profile.smoothed[static_cast<size_t>(extreme + 1)];
  const double denominator = a - 2 * b + c;
  const double offset = denominator == 0 ? 0.0 : std::clamp(0.5 * (a - c) / denominator, -0.5, 0.5);
  return SubpixelCrossing{profile.start + extreme + offset, strength};
}

template <bool kAlongRow>
std::optional<SubpixelCrossing> refine(const cv::Mat& grey, int fixed, double start, SeamProfile profile,
                                       const SubpixelOptions& options) {
  SP_CHECK(profile != SeamProfile::kAuto, "resolve the profile before refining");
  SP_CHECK(grey.channels() == 1 && (grey.depth() == CV_8U || grey.depth() == CV_32F),
           "grey must be 8U or 32F, 1 channel");
  SP_CHECK(options.half_window >= 2 && options.half_window <= kMaxWindow - 2, "half_window out of range");
  const int centre = static_cast<int>(detail::roundToLong(start));
  Profile samples;
  if (!sampleProfile<kAlongRow>(grey, fixed, centre, options.half_window, samples)) return std::nullopt;
  auto position = refineProfile(samples, centre - samples.start, profile);
  if (position && std::abs(position->position - start) > options.half_window) return std::nullopt;
  return position;
}

}  // namespace

const char* seamProfileName(SeamProfile profile) {
  switch (profile) {
    case SeamProfile::kAuto:
      return "auto";
    case SeamProfile::kDarkLine:
      return "dark line";
    case SeamProfile::kBrightLine:
      return "bright line";
    case SeamProfile::kStep:
      return "step edge";
  }
  return "?";
}

std::optional<SubpixelCrossing> measureAlongRow(const cv::Mat& grey, int v, double u0, SeamProfile profile,
                                                const SubpixelOptions& options) {
  return refine<true>(grey, v, u0, profile, options);
}

std::optional<SubpixelCrossing> measureAlongColumn(const cv::Mat& grey, int u, double v0, SeamProfile profile,
                                                   const SubpixelOptions& options) {
  return refine<false>(grey, u, v0, profile, options);
}

std::optional<double> refineAlongRow(const cv::Mat& grey, int v, double u0, SeamProfile profile,
                                     const SubpixelOptions& options) {
  const auto crossing = refine<true>(grey, v, u0, profile, options);
  if (!crossing) return std::nullopt;
  return crossing->position;
}

std::optional<double> refineAlongColumn(const cv::Mat& grey, int u, double v0, SeamProfile profile,
                                        const SubpixelOptions& options) {
  const auto crossing = refine<false>(grey, u, v0, profile, options);
  if (!crossing) return std::nullopt;
  return crossing->position;
}

SeamProfile classifySeamProfile(const cv::Mat& grey, const std::vector<cv::Point>& pixels,
                                const SubpixelOptions& options) {
  int dark = 0, bright = 0, step = 0;
  const size_t stride = std::max<size_t>(1, pixels.size() / 200);
  for (size_t i = 0; i < pixels.size(); i += stride) {
    const cv::Point p = pixels[i];
    // Across the seam: along the row where it is steep, along the column where it runs near
    // the scanlines; the profile that varies more is the one across it (along the seam a
    // profile is nearly flat, and a shallow dark line's two flanks read as a step edge).
    Profile along_row, along_column;
    const bool row_ok = sampleProfile<true>(grey, p.y, p.x, options.half_window, along_row);
    const bool column_ok = sampleProfile<false>(grey, p.x, p.y, options.half_window, along_column);
    auto range = [](const Profile& profile) {
      double low = profile.smoothed[0], high = profile.smoothed[0];
      for (int k = 0; k < profile.count; ++k) {
        low = std::min<double>(low, profile.smoothed[static_cast<size_t>(k)]);
        high = std::max<double>(high, profile.smoothed[static_cast<size_t>(k)]);
      }
      return high - low;
    };
    if (!row_ok && !column_ok) continue;
    const Profile& samples =
        !column_ok ? along_row
                   : (!row_ok ? along_column : (range(along_column) > range(along_row) ? along_column : along_row));
    const int n = samples.count;
    const double left = (samples.smoothed[0] + samples.smoothed[1]) / 2;
    const double right =
        (samples.smoothed[static_cast<size_t>(n - 1)] + samples.smoothed[static_cast<size_t>(n - 2)]) / 2;
    double low = samples.smoothed[0], high = samples.smoothed[0];
    for (int k = 0; k < n; ++k) {
      low = std::min<double>(low, samples.smoothed[static_cast<size_t>(k)]);
      high = std::max<double>(high, samples.smoothed[static_cast<size_t>(k)]);
    }
    const double sides = (left + right) / 2;
    const double dip = sides - low, bump = high - sides, jump = std::abs(left - right);
    if (jump > 0.6 * std::max(dip, bump)) {
      ++step;
    } else if (dip >= bump) {
      ++dark;
    } else {
      ++bright;
    }
  }
  if (step >= dark && step >= bright) return SeamProfile::kStep;
  return dark >= bright ? SeamProfile::kDarkLine : SeamProfile::kBrightLine;
}

}  // namespace seampilot
