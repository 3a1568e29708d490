#include "seampilot/core/disparity.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace seampilot {

std::string toString(DisparityMethod method) {
  return method == DisparityMethod::kBirchfieldTomasi ? "bt" : "sgbm";
}

Result<DisparityMethod> disparityMethodFromString(const std::string& name) {
  if (name == "bt") return DisparityMethod::kBirchfieldTomasi;
  if (name == "sgbm") return DisparityMethod::kSgbm;
  return Status::error("unknown disparity method '" + name + "' (choose bt or sgbm)");
}

Status SgbmParameters::validate() const {
  if (block_size < 1 || block_size > 11 || block_size % 2 == 0) {
    return Status::error(detail::concat("SGBM block_size must be odd in [1, 11], got ", block_size));
  }
  if (uniqueness_ratio < 0 || uniqueness_ratio > 100) {
    return Status::error(detail::concat("SGBM uniqueness_ratio must be in [0, 100], got ", uniqueness_ratio));
  }
  if (speckle_window < 0)
    return Status::error(detail::concat("SGBM speckle_window must be >= 0, got ", speckle_window));
  if (speckle_range < 0) return Status::error(detail::concat("SGBM speckle_range must be >= 0, got ", speckle_range));
  return Status::ok();
}

namespace {

void checkPair(const cv::Mat& left, const cv::Mat& right) {
  SP_CHECK(!left.empty() && !right.empty(), "empty image");
  SP_CHECK(left.size() == right.size(), "left ", left.cols, "x", left.rows, " and right ", right.cols, "x", right.rows,
           " images differ in size");
  for (const cv::Mat* image : {&left, &right}) {
    SP_CHECK(image->depth() == CV_8U && (image->channels() == 1 || image->channels() == 3),
             "images must be CV_8UC1 or CV_8UC3, got type ", image->type());
  }
}

class BtMatcher final : public DisparityMatcher {
 public:
  explicit BtMatcher(const BtStereoParameters& parameters) : parameters_(parameters) {
    const Status status = parameters.validate();
    SP_CHECK(status.isOk(), "BT parameters: ", status.message());
  }
  DisparityMethod method() const override { return DisparityMethod::kBirchfieldTomasi; }
  int maxDisparity() const override { return parameters_.max_disparity; }
  cv::Mat compute(const cv::Mat& left, const cv::Mat& right) const override {
    checkPair(left, right);
    return computeBtDisparity(left, right, parameters_);
  }

 private:
  BtStereoParameters parameters_;
};

class SgbmMatcher final : public DisparityMatcher {
 public:
  SgbmMatcher(int max_disparity, const SgbmParameters& parameters) : max_disparity_(max_disparity) {
    SP_CHECK(max_disparity >= 1 && max_disparity <= 1023, "max_disparity must be in [1, 1023], got ", max_disparity);
    const Status status = parameters.validate();
    SP_CHECK(status.isOk(), status.message());
    const int disparities = (max_disparity + 1 + 15) / 16 * 16;
    const int area = parameters.block_size * parameters.block_size;
    sgbm_ =
        cv::StereoSGBM::create(0, disparities, parameters.block_size, 8 * area, 32 * area, parameters.disp12_max_diff,
                               0, parameters.uniqueness_ratio, parameters.speckle_window, parameters.speckle_range,
                               parameters.three_way ? cv::StereoSGBM::MODE_SGBM_3WAY : cv::StereoSGBM::MODE_SGBM);
  }
  DisparityMethod method() const override { return DisparityMethod::kSgbm; }
  int maxDisparity() const override { return max_disparity_; }
  cv::Mat compute(const cv::Mat& left, const cv::Mat& right) const override {
    checkPair(left, right);
    cv::Mat raw;
    sgbm_->compute(left, right, raw);  // CV_16S, x 16, (minDisparity - 1) * 16 when invalid
    cv::Mat result(raw.size(), CV_16U);
    const int limit = max_disparity_ * 16;
    for (int y = 0; y < raw.rows; ++y) {
      const std::int16_t* in = raw.ptr<std::int16_t>(y);
      std::uint16_t* out = result.ptr<std::uint16_t>(y);
      for (int x = 0; x < raw.cols; ++x) out[x] = in[x] > 0 && in[x] <= limit ? std::uint16_t(in[x]) : 0;
    }
    return result;
  }

 private:
  int max_disparity_;
  cv::Ptr<cv::StereoSGBM> sgbm_;
};

}  // namespace

std::unique_ptr<DisparityMatcher> makeBtMatcher(const BtStereoParameters& parameters) {
  return std::make_unique<BtMatcher>(parameters);
}

std::unique_ptr<DisparityMatcher> makeSgbmMatcher(int max_disparity, const SgbmParameters& parameters) {
  return std::make_unique<SgbmMatcher>(max_disparity, parameters);
}

DisparityAccuracy evaluateDisparity(const cv::Mat& disparity16, const cv::Mat& ground_truth, double gt_scale,
                                    double threshold_px) {
  SP_CHECK(disparity16.type() == CV_16UC1, "disparity must be CV_16UC1, got type ", disparity16.type());
  SP_CHECK(ground_truth.type() == CV_8UC1 || ground_truth.type() == CV_16UC1,
           "ground truth must be CV_8UC1 or CV_16UC1, got type ", ground_truth.type());
  SP_CHECK(disparity16.size() == ground_truth.size(), "disparity ", disparity16.cols, "x", disparity16.rows,
           " vs ground truth ", ground_truth.cols, "x", ground_truth.rows);
  SP_CHECK(std::isfinite(gt_scale) && gt_scale > 0, "gt_scale ", gt_scale);
  SP_CHECK(std::isfinite(threshold_px) && threshold_px >= 0, "threshold_px ", threshold_px);
  cv::Mat truth;
  ground_truth.convertTo(truth, CV_32F);
  DisparityAccuracy accuracy;
  for (int y = 0; y < truth.rows; ++y) {
    const float* gt = truth.ptr<float>(y);
    const std::uint16_t* estimate = disparity16.ptr<std::uint16_t>(y);
    for (int x = 0; x < truth.cols; ++x) {
      if (gt[x] <= 0) continue;
      ++accuracy.known;
      if (estimate[x] == 0) {
        ++accuracy.unestimated;
        ++accuracy.bad;
      } else if (std::abs(estimate[x] / 16.0 - gt[x] * gt_scale) > threshold_px) {
        ++accuracy.bad;
      }
    }
  }
  if (accuracy.known > 0) {
    accuracy.bad_rate = double(accuracy.bad) / double(accuracy.known);
    accuracy.density = double(accuracy.known - accuracy.unestimated) / double(accuracy.known);
    const long long estimated = accuracy.known - accuracy.unestimated;
    accuracy.bad_rate_estimated = estimated > 0 ? double(accuracy.bad - accuracy.unestimated) / double(estimated) : 0.0;
  }
  return accuracy;
}

cv::Mat colourizeDisparity(const cv::Mat& disparity16, int max_disparity) {
  SP_CHECK(disparity16.type() == CV_16UC1, "disparity must be CV_16UC1, got type ", disparity16.type());
  SP_CHECK(max_disparity >= 1, "max_disparity ", max_disparity);
  cv::Mat scaled;
  disparity16.convertTo(scaled, CV_8U, 255.0 / (16.0 * max_disparity));
  cv::Mat colour;
  cv::applyColorMap(scaled, colour, cv::COLORMAP_JET);
  colour.setTo(cv::Scalar::all(0), disparity16 == 0);
  return colour;
}

std::optional<double> medianDisparity(const cv::Mat& disparity16, const cv::Rect& roi) {
  SP_CHECK(disparity16.type() == CV_16UC1, "disparity must be CV_16UC1, got type ", disparity16.type());
  const cv::Rect clipped = roi & cv::Rect(0, 0, disparity16.cols, disparity16.rows);
  if (clipped.area() == 0) return std::nullopt;
  std::vector<std::uint16_t> values;
  values.reserve(std::size_t(clipped.area()));
  for (int y = clipped.y; y < clipped.y + clipped.height; ++y) {
    const std::uint16_t* row = disparity16.ptr<std::uint16_t>(y);
    for (int x = clipped.x; x < clipped.x + clipped.width; ++x) {
      if (row[x] > 0) values.push_back(row[x]);
    }
  }
  if (values.size() * 4 < std::size_t(clipped.area())) return std::nullopt;
  const auto middle = values.begin() + std::ptrdiff_t(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle / 16.0;
}

}  // namespace seampilot
