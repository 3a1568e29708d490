// The dense baseline of issue 3's speed and accuracy targets: OpenCV's StereoSGBM over a
// PSVS complex image, then its disparities sampled along a seam and triangulated. Shared by
// tests/core/dense_baseline_test.cpp (accuracy) and tests/benchmarks/seam_path_benchmark.cpp
// (speed) so both measure the same configuration. Header-only: the benchmarks do not link
// the test support library.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "seampilot/core/correspondence.h"
#include "seampilot/core/pipeline.h"

namespace seampilot::test {

// The benchmark's 3-step pipeline (config/pipelines/dark_line_centre.yml: gaussian 3, otsu
// inverted, thin), which the accuracy test runs too.
inline Pipeline benchmarkPipeline() {
  Pipeline pipeline;
  pipeline.steps = {PipelineStep{"gaussian", {{"ksize", 3}}, ""}, PipelineStep{"otsu", {{"invert", 1}}, ""},
                    PipelineStep{"thin", {}, ""}};
  return pipeline;
}

// A complex image matched against itself: SGBM's "left" pixel x matches x - d, so the
// reference copy is the one whose partner lies at smaller u (for a PSVS the left view's,
// ViewRole::kLeft), and minDisparity > 0 keeps the zero-disparity self-match out.
struct SgbmDisparityRange {
  int min_disparity = 0;
  int num_disparities = 16;  // a multiple of 16, as SGBM needs
};

// The disparities (d = -offset) the geometry's depth range allows at the seams' pixels.
inline SgbmDisparityRange sgbmRangeFor(const MatchGeometry& geometry, ViewRole role,
                                       const std::vector<std::vector<cv::Point>>& seams) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const auto& seam : seams) {
    for (const auto& p : seam) {
      const auto [offset_low, offset_high] = geometry.offsetRange(role, cv::Point2d(p));
      low = std::min(low, -offset_high);
      high = std::max(high, -offset_low);
    }
  }
  SgbmDisparityRange range;
  range.min_disparity = std::max(1, static_cast<int>(std::floor(low)) - 2);
  const int span = static_cast<int>(std::ceil(high)) + 2 - range.min_disparity;
  range.num_disparities = std::max(16, (span + 15) / 16 * 16);
  return range;
}

// SGBM with OpenCV's recommended smoothness terms for a 5x5 block on one channel
// (P1 = 8 * 25, P2 = 32 * 25), uniqueness 10 %, speckle filter 100 px / 2 px.
inline cv::Ptr<cv::StereoSGBM> makeSeamBaselineSgbm(const SgbmDisparityRange& range) {
  constexpr int kBlock = 5;
  return cv::StereoSGBM::create(range.min_disparity, range.num_disparities, kBlock, 8 * kBlock * kBlock,
                                32 * kBlock * kBlock, 1, 0, 10, 100, 2, cv::StereoSGBM::MODE_SGBM);
}

struct DenseSeamSamples {
  std::vector<Eigen::Vector3d> points;  // triangulated, camera frame
  size_t seam_pixels = 0;
  size_t valid = 0;  // pixels with a disparity inside the range
};

// The disparity at each seam pixel (SGBM's 1/16 px), its match on the other view's row,
// triangulated by the geometry.
inline DenseSeamSamples sampleDisparityAlongSeam(const cv::Mat& disparity16, const MatchGeometry& geometry,
                                                 ViewRole role, const std::vector<cv::Point>& seam,
                                                 const SgbmDisparityRange& range) {
  DenseSeamSamples samples;
  samples.seam_pixels = seam.size();
  for (const auto& p : seam) {
    const double disparity = disparity16.at<short>(p.y, p.x) / 16.0;
    if (disparity < range.min_disparity) continue;  // SGBM's "no estimate" is minDisparity - 1
    ++samples.valid;
    const cv::Point2d reference(p);
    const double other_u = reference.x - disparity;
    const cv::Point2d other(other_u, geometry.otherRow(role, reference, other_u));
    if (const auto triangulated = geometry.triangulate(role, reference, other)) {
      samples.points.push_back(triangulated->camera_point);
    }
  }
  return samples;
}

}  // namespace seampilot::test
