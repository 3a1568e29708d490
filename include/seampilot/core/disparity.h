// Dense disparity behind one interface: our Birchfield-Tomasi DP (bt_stereo.h) or OpenCV's
// StereoSGBM. Both return CV_16U, disparity x 16, 0 = unknown, on rectified pairs (left
// image as reference). Also the accuracy measure against ground truth and the display
// helpers of the live view (colour map, distance at the centre).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "seampilot/core/bt_stereo.h"
#include "seampilot/core/error.h"

namespace seampilot {

enum class DisparityMethod { kBirchfieldTomasi, kSgbm };
std::string toString(DisparityMethod method);                                // "bt", "sgbm"
Result<DisparityMethod> disparityMethodFromString(const std::string& name);  // names the choices

// OpenCV StereoSGBM settings (P1 = 8 * block^2, P2 = 32 * block^2 as in OpenCV's samples).
struct SgbmParameters {
  int block_size = 5;  // odd, 1..11
  int uniqueness_ratio = 10;
  int speckle_window = 100;  // 0 disables the speckle filter
  int speckle_range = 2;
  int disp12_max_diff = 1;
  bool three_way = true;  // MODE_SGBM_3WAY (multi-threaded) instead of MODE_SGBM
  [[nodiscard]] Status validate() const;
};

class DisparityMatcher {
 public:
  virtual ~DisparityMatcher() = default;
  [[nodiscard]] virtual DisparityMethod method() const = 0;
  // Largest disparity the matcher can return (inclusive).
  [[nodiscard]] virtual int maxDisparity() const = 0;
  // Same-size CV_8UC1 / CV_8UC3 images (ContractError otherwise).
  [[nodiscard]] virtual cv::Mat compute(const cv::Mat& left, const cv::Mat& right) const = 0;
};

// Throws ContractError on parameters that do not validate. For SGBM, max_disparity + 1 is
// rounded up to a multiple of 16 (OpenCV's rule) and larger disparities are cut off.
std::unique_ptr<DisparityMatcher> makeBtMatcher(const BtStereoParameters& parameters);
std::unique_ptr<DisparityMatcher> makeSgbmMatcher(int max_disparity, const SgbmParameters& parameters = {});

struct DisparityAccuracy {
  long long known = 0;              // ground-truth pixels with a value
  long long bad = 0;                // of those: no estimate, or off by more than the threshold
  long long unestimated = 0;        // of those: no estimate (counted in bad)
  double bad_rate = 0.0;            // bad / known
  double bad_rate_estimated = 0.0;  // (bad - unestimated) / (known - unestimated)
  double density = 0.0;             // (known - unestimated) / known
};

// `disparity16` as the matchers return it; `ground_truth` CV_8U / CV_16U whose value times
// gt_scale is the disparity in pixels (0 = unknown). Contract: same size, gt_scale > 0,
// threshold_px >= 0.
DisparityAccuracy evaluateDisparity(const cv::Mat& disparity16, const cv::Mat& ground_truth, double gt_scale,
                                    double threshold_px = 1.0);

// BGR display: disparities 0..max_disparity through a colour map (near = warm), unknown black.
cv::Mat colourizeDisparity(const cv::Mat& disparity16, int max_disparity);

// Median disparity (px) of the known pixels in `roi` (clipped to the image); none when
// fewer than a quarter of them are known.
std::optional<double> medianDisparity(const cv::Mat& disparity16, const cv::Rect& roi);

}  // namespace seampilot
