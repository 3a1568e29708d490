// Birchfield-Tomasi scanline stereo ("Depth Discontinuities by Pixel-to-Pixel Stereo",
// IJCV 35(3), 1999), our own implementation (docs/pilot.md):
//
//   - the sampling-insensitive dissimilarity d(xL, xR) = min(dbar(xL, xR), dbar(xR, xL)),
//     dbar(xL, xR) = max(0, IL(xL) - Imax, Imin - IL(xL)) over the linearly interpolated right
//     intensities at xR and xR +- 1/2 (btDissimilarity());
//   - per scanline, the match sequence of least cost
//       N_occ * occlusion_penalty - N_match * match_reward + sum of dissimilarities
//     by dynamic programming over (left column, disparity) in O(width * disparities) with
//     three states (match, left-occluded gap, right occlusion), depth discontinuities only
//     beside intensity gradients (BT's rule);
//   - the classic post-processing: disparities of reliable vertical runs (>= reliability
//     threshold pixels of equal disparity) spread up and down their column into less
//     reliable pixels, stopping at vertical intensity gradients of the left image and at
//     pixels protected by the buffer factor.
//
// Output as OpenCV's matchers: CV_16U, disparity x 16, 0 = unknown (so disparity 0, a
// point at infinity, reads as unknown too). Rows are independent: bands of rows run on
// `threads` threads (cv::parallel_for_), the inner loops over disparities on AVX2 when the
// CPU has it (chosen at run time), else on OpenCV's 128-bit intrinsics (SSE2 / NEON); both
// give the same disparities bit for bit.
#pragma once

#include <opencv2/core.hpp>

#include "seampilot/core/error.h"

namespace seampilot {

// Which vector code runs the cost volume and the DP (the result is the same).
enum class BtSimd {
  kAuto,      // AVX2 when the CPU has it, else the baseline
  kBaseline,  // 128-bit (SSE2 / NEON)
  kAvx2,      // 256-bit; parameters do not validate on a CPU without AVX2
};

// Whether this build and CPU can run the AVX2 kernels.
bool btAvx2Supported();

// The seed's five parameters (seed 001 §4.1.2) and two extensions. Intensities in grey
// levels of 8-bit images.
struct BtStereoParameters {
  // Largest disparity searched (inclusive): disparities 0..max_disparity. The seed tunes it to
  // the rig and the working distance; 63 gives the 64 disparities of a 640 x 480 view.
  int max_disparity = 63;
  int occlusion_penalty = 25;  // per occlusion (depth discontinuity), grey levels
  int match_reward = 5;        // per matched pixel, grey levels
  // A pixel whose vertical run of equal disparity has at least this many pixels is reliable;
  // reliable runs spread over their less reliable column neighbours.
  int reliability_threshold = 15;
  // Buffer around moderately reliable runs, in percent: a spreading run of length L does not
  // overwrite a pixel whose own run is >= L * factor / 100 pixels (nor a reliable one).
  int reliability_buffer_factor = 25;

  // Extensions (not in BT): the dissimilarity summed over a cost_window x cost_window box
  // before the DP (1 = the classic pixel-to-pixel cost; odd, <= 7), and a median filter of
  // the result (0 = none, 3 or 5).
  int cost_window = 1;
  // Extension: a disparity step of +-1 between neighbouring matches (a slanted surface, which
  // BT can only follow by occlusions at intensity gradients) costs this much (grey levels);
  // 255 disables it.
  int slant_penalty = 8;
  // Extension: add the same dissimilarity on the horizontal derivative images (robust to a
  // brightness offset between the cameras, as StereoSGBM's prefilter).
  bool gradient_cost = true;
  int median_size = 5;
  // Left-occluded pixels take the disparity of their background neighbour (the smaller one)
  // instead of staying unknown.
  bool fill_occlusions = true;
  // Extension: a second DP with the right image as reference; left matches it does not confirm
  // (to within 1 px) are unknown, or filled as occlusions with fill_occlusions. Twice the time.
  bool left_right_check = false;

  // Execution only (the disparities do not depend on them): the rows are split into this
  // many bands run in parallel (0 = cv::getNumThreads(); 1 = on the calling thread only),
  // and the vector code used.
  int threads = 0;
  BtSimd simd = BtSimd::kAuto;

  // Names the field and the allowed range.
  [[nodiscard]] Status validate() const;
};

// The BT dissimilarity between left pixel x_left and right pixel x_right of two rows of
// `width` 8-bit pixels (the rows' ends replicate). Contract: 0 <= x < width for both.
double btDissimilarity(const unsigned char* left_row, const unsigned char* right_row, int width, int x_left,
                       int x_right);

// Left and right rectified images of one size, CV_8UC1 or CV_8UC3 (converted to grey).
// Throws ContractError on other types, different sizes or parameters that do not validate.
cv::Mat computeBtDisparity(const cv::Mat& left, const cv::Mat& right, const BtStereoParameters& parameters = {});

}  // namespace seampilot
