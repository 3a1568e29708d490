#include "seampilot/core/bt_stereo.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seampilot/core/disparity.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

// Smooth random texture (blurred noise), 8-bit, deterministic per test.
cv::Mat texture(int width, int height, double blur = 1.5) {
  cv::Mat noise(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) noise.at<float>(y, x) = float(test::uniform(0, 255));
  }
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), blur);
  cv::Mat grey;
  cv::normalize(noise, noise, 20, 235, cv::NORM_MINMAX);
  noise.convertTo(grey, CV_8U);
  return grey;
}

// Right image of a fronto-parallel two-layer scene: background at disparity `back`,
// a square [x0, x0 + size) x [y0, y0 + size) of the left image at disparity `front`.
struct LayeredPair {
  cv::Mat left, right, truth;  // truth: disparity in px (CV_8U), 0 = occluded in the right view
};

LayeredPair layeredPair(int width, int height, int back, int front, cv::Rect square) {
  const cv::Mat background = texture(width + 64, height, 1.2);
  const cv::Mat foreground = texture(width + 64, height, 1.2);
  LayeredPair pair;
  pair.left.create(height, width, CV_8U);
  pair.right.create(height, width, CV_8U);
  pair.truth.create(height, width, CV_8U);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool in_front = square.contains(cv::Point(x, y));
      pair.left.at<std::uint8_t>(y, x) =
          in_front ? foreground.at<std::uint8_t>(y, x) : background.at<std::uint8_t>(y, x);
      pair.truth.at<std::uint8_t>(y, x) = std::uint8_t(in_front ? front : back);
    }
    for (int r = 0; r < width; ++r) {
      // Right pixel r sees the square where r + front falls in it, else the background.
      const bool in_front = square.contains(cv::Point(r + front, y));
      pair.right.at<std::uint8_t>(y, r) =
          in_front ? foreground.at<std::uint8_t>(y, r + front) : background.at<std::uint8_t>(y, r + back);
    }
    // Left pixels whose match is hidden in the right view (just left of the square) or outside it.
    for (int x = 0; x < width; ++x) {
      const bool in_front = square.contains(cv::Point(x, y));
      const int r = x - (in_front ? front : back);
      const bool hidden = r < 0 || (!in_front && square.contains(cv::Point(r + front, y)));
      if (hidden) pair.truth.at<std::uint8_t>(y, x) = 0;
    }
  }
  return pair;
}

TEST(BtDissimilarity, MatchesTheDefinitionAndIgnoresHalfPixelSampling) {
  // A linear ramp sampled half a pixel apart: the interpolated intensities meet, so 0.
  std::vector<unsigned char> left(16), right(16);
  for (int x = 0; x < 16; ++x) {
    left[x] = static_cast<unsigned char>(10 * x + 5);
    right[x] = static_cast<unsigned char>(10 * x);
  }
  EXPECT_DOUBLE_EQ(btDissimilarity(left.data(), right.data(), 16, 5, 5), 0.0);
  EXPECT_DOUBLE_EQ(btDissimilarity(left.data(), right.data(), 16, 5, 6), 0.0);
  // A plain absolute difference would give 5 and 5; two pixels away it is 15 vs BT's 10.
  EXPECT_DOUBLE_EQ(btDissimilarity(left.data(), right.data(), 16, 5, 7), 10.0);
  // Flat rows: the plain difference.
  std::vector<unsigned char> flat_left(8, 100), flat_right(8, 70);
  EXPECT_DOUBLE_EQ(btDissimilarity(flat_left.data(), flat_right.data(), 8, 3, 3), 30.0);
  // Symmetric: min of both directions.
  EXPECT_DOUBLE_EQ(btDissimilarity(left.data(), right.data(), 16, 4, 9),
                   btDissimilarity(right.data(), left.data(), 16, 9, 4));
  EXPECT_THROW((void)btDissimilarity(left.data(), right.data(), 16, 16, 0), ContractError);
  EXPECT_THROW((void)btDissimilarity(left.data(), right.data(), 16, 0, -1), ContractError);
}

TEST(BtStereo, ParametersValidateAndNameTheField) {
  EXPECT_TRUE(BtStereoParameters{}.validate());
  const BtStereoParameters defaults;
  EXPECT_EQ(defaults.occlusion_penalty, 25);
  EXPECT_EQ(defaults.match_reward, 5);
  EXPECT_EQ(defaults.reliability_threshold, 15);
  EXPECT_EQ(defaults.reliability_buffer_factor, 25);
  auto message = [](auto change) {
    BtStereoParameters p;
    change(p);
    return p.validate().message();
  };
  EXPECT_THAT(message([](BtStereoParameters& p) { p.max_disparity = 0; }), HasSubstr("max_disparity"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.occlusion_penalty = -1; }), HasSubstr("occlusion_penalty"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.match_reward = 300; }), HasSubstr("match_reward"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.reliability_threshold = 0; }), HasSubstr("reliability_threshold"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.reliability_buffer_factor = 101; }),
              HasSubstr("reliability_buffer_factor"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.cost_window = 4; }), HasSubstr("cost_window"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.cost_window = 7; }), HasSubstr("gradient_cost"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.median_size = 4; }), HasSubstr("median_size"));
  EXPECT_THAT(message([](BtStereoParameters& p) { p.slant_penalty = -2; }), HasSubstr("slant_penalty"));
}

TEST(BtStereo, BadImagesAreContractErrors) {
  const cv::Mat left = texture(64, 32);
  BtStereoParameters p;
  p.max_disparity = 15;
  EXPECT_THROW((void)computeBtDisparity(left, texture(63, 32), p), ContractError);
  EXPECT_THROW((void)computeBtDisparity(left, cv::Mat(32, 64, CV_16U, cv::Scalar(0)), p), ContractError);
  EXPECT_THROW((void)computeBtDisparity(cv::Mat(), cv::Mat(), p), ContractError);
  p.median_size = 2;
  EXPECT_THROW((void)computeBtDisparity(left, left, p), ContractError);
}

TEST(BtStereo, RecoversAConstantShiftAndKeepsTheInputs) {
  const int shift = 11;
  const cv::Mat wide = texture(320 + shift, 120);
  const cv::Mat left = wide(cv::Rect(0, 0, 320, 120)).clone();
  const cv::Mat right = wide(cv::Rect(shift, 0, 320, 120)).clone();  // right(r) = left(r + shift)
  const cv::Mat left_copy = left.clone(), right_copy = right.clone();
  BtStereoParameters p;
  p.max_disparity = 31;
  const cv::Mat disparity = computeBtDisparity(left, right, p);
  ASSERT_EQ(disparity.type(), CV_16UC1);
  ASSERT_EQ(disparity.size(), left.size());
  EXPECT_EQ(cv::norm(left, left_copy, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(right, right_copy, cv::NORM_INF), 0);
  int correct = 0, counted = 0;
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = shift; x < disparity.cols; ++x) {
      ++counted;
      correct += disparity.at<std::uint16_t>(y, x) == shift * 16;
    }
  }
  EXPECT_GE(double(correct) / counted, 0.99) << correct << " of " << counted;
}

TEST(BtStereo, SeparatesTwoLayersAtTheirDisparities) {
  const LayeredPair pair = layeredPair(320, 200, 6, 22, cv::Rect(110, 50, 110, 100));
  BtStereoParameters p;
  p.max_disparity = 31;
  const cv::Mat disparity = computeBtDisparity(pair.left, pair.right, p);
  const DisparityAccuracy accuracy = evaluateDisparity(disparity, pair.truth, 1.0, 1.0);
  std::printf("two layers: bad %.4f over %lld known pixels\n", accuracy.bad_rate, accuracy.known);
  EXPECT_LE(accuracy.bad_rate, 0.02);
  // The occluded strip left of the square takes the background's disparity (fill_occlusions).
  EXPECT_EQ(disparity.at<std::uint16_t>(100, 104), 6 * 16);
}

TEST(BtStereo, SameResultOnOneThreadAndOnAll) {
  const LayeredPair pair = layeredPair(200, 90, 4, 15, cv::Rect(60, 20, 70, 50));
  for (const int window : {1, 3}) {
    BtStereoParameters p;
    p.max_disparity = 23;
    p.cost_window = window;
    p.threads = 1;
    const cv::Mat one = computeBtDisparity(pair.left, pair.right, p);
    for (const int threads : {0, 2, 7}) {
      p.threads = threads;
      EXPECT_EQ(cv::norm(computeBtDisparity(pair.left, pair.right, p), one, cv::NORM_INF), 0)
          << "window " << window << " threads " << threads;
    }
    // The parameter alone decides: OpenCV's own setting does not matter.
    const int previous = cv::getNumThreads();
    cv::setNumThreads(1);
    p.threads = 2;
    const cv::Mat pinned = computeBtDisparity(pair.left, pair.right, p);
    cv::setNumThreads(previous);
    EXPECT_EQ(cv::norm(pinned, one, cv::NORM_INF), 0) << "window " << window;
  }
  BtStereoParameters bad;
  bad.threads = -1;
  EXPECT_THAT(bad.validate().message(), HasSubstr("threads"));
  EXPECT_THROW((void)computeBtDisparity(pair.left, pair.right, bad), ContractError);
}

TEST(BtStereo, Avx2AndBaselineKernelsGiveBitIdenticalDisparities) {
  if (!btAvx2Supported()) {
    BtStereoParameters p;
    p.simd = BtSimd::kAvx2;
    EXPECT_THAT(p.validate().message(), HasSubstr("AVX2"));
    GTEST_SKIP() << "no AVX2 on this CPU: only the baseline runs";
  }
  // Synthetic layers with disparity counts that are and are not multiples of the vector widths,
  // every cost variant, and the real Aloe pair at the 64 disparities.
  const LayeredPair pair = layeredPair(203, 70, 5, 19, cv::Rect(50, 15, 90, 40));
  int compared = 0;
  for (const int max_disparity : {7, 23, 31, 40}) {
    for (const int window : {1, 3, 5}) {
      for (const bool gradient : {false, true}) {
        BtStereoParameters p;
        p.max_disparity = max_disparity;
        p.cost_window = window;
        p.gradient_cost = gradient;
        p.median_size = 0;
        p.simd = BtSimd::kBaseline;
        const cv::Mat baseline = computeBtDisparity(pair.left, pair.right, p);
        p.simd = BtSimd::kAvx2;
        const cv::Mat avx2 = computeBtDisparity(pair.left, pair.right, p);
        EXPECT_EQ(cv::norm(baseline, avx2, cv::NORM_INF), 0)
            << "max_disparity " << max_disparity << " window " << window << " gradient " << gradient;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 24);
  const auto dir = test::sharedDataDir() / "opencv-samples";
  cv::Mat left = cv::imread((dir / "aloeL.jpg").string(), cv::IMREAD_GRAYSCALE);
  cv::Mat right = cv::imread((dir / "aloeR.jpg").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty() || right.empty()) << "Aloe images missing in " << dir;
  cv::resize(left, left, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  cv::resize(right, right, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  BtStereoParameters p;
  p.simd = BtSimd::kBaseline;
  const cv::Mat baseline = computeBtDisparity(left, right, p);
  p.simd = BtSimd::kAvx2;
  const cv::Mat avx2 = computeBtDisparity(left, right, p);
  EXPECT_EQ(cv::norm(baseline, avx2, cv::NORM_INF), 0);
  EXPECT_GT(cv::countNonZero(avx2), 640 * 480 / 2);  // not two empty images
}

TEST(BtStereo, LeftRightCheckLeavesTheOccludedStripUnknownOrFilled) {
  // Square at 22 px over a background at 6 px: the 16 px left of the square are seen by the
  // left camera only.
  const LayeredPair pair = layeredPair(320, 200, 6, 22, cv::Rect(110, 50, 110, 100));
  BtStereoParameters p;
  p.max_disparity = 31;
  p.left_right_check = true;
  p.fill_occlusions = false;
  p.median_size = 0;
  const cv::Mat unfilled = computeBtDisparity(pair.left, pair.right, p);
  int strip = 0, strip_unknown = 0;
  for (int y = 60; y < 140; ++y) {
    for (int x = 95; x < 109; ++x) {
      ++strip;
      strip_unknown += unfilled.at<std::uint16_t>(y, x) == 0;
    }
  }
  const DisparityAccuracy visible = evaluateDisparity(unfilled, pair.truth, 1.0);
  std::printf("left-right check: strip %d of %d unknown; visible bad %.4f, density %.3f\n", strip_unknown, strip,
              visible.bad_rate_estimated, visible.density);
  EXPECT_GE(strip_unknown, strip * 9 / 10);
  EXPECT_LE(visible.bad_rate_estimated, 0.01);
  EXPECT_GE(visible.density, 0.97);
  p.fill_occlusions = true;
  p.median_size = 5;
  const cv::Mat filled = computeBtDisparity(pair.left, pair.right, p);
  EXPECT_LE(evaluateDisparity(filled, pair.truth, 1.0).bad_rate, 0.02);
  EXPECT_EQ(filled.at<std::uint16_t>(100, 104), 6 * 16);  // the strip takes the background
}

TEST(BtStereo, ReusedWorkspacesDoNotLeakBetweenSizes) {
  // Each thread keeps its buffers between calls; a call at another size or disparity range
  // in between must not change the next result.
  const LayeredPair large = layeredPair(240, 80, 6, 20, cv::Rect(70, 20, 80, 40));
  const LayeredPair small = layeredPair(150, 60, 3, 12, cv::Rect(40, 10, 50, 30));
  BtStereoParameters p;
  p.max_disparity = 31;
  p.threads = 1;
  const cv::Mat first = computeBtDisparity(large.left, large.right, p);
  BtStereoParameters other = p;
  other.max_disparity = 15;
  other.cost_window = 3;
  (void)computeBtDisparity(small.left, small.right, other);
  (void)computeBtDisparity(small.left, small.right, p);
  EXPECT_EQ(cv::norm(computeBtDisparity(large.left, large.right, p), first, cv::NORM_INF), 0);
}

TEST(BtStereo, ColumnPostProcessingFillsShortRunsFromReliableOnes) {
  // A flat region (no intensity gradients): pure DP leaves streaks there; the reliable
  // runs of the textured surround spread over them. With the post-processing the known
  // share does not get worse and typically improves.
  LayeredPair pair = layeredPair(240, 160, 5, 18, cv::Rect(80, 40, 90, 80));
  BtStereoParameters with;
  with.max_disparity = 31;
  with.median_size = 0;
  BtStereoParameters without = with;
  without.reliability_threshold = 100000;  // nothing is reliable: no propagation
  const double bad_with = evaluateDisparity(computeBtDisparity(pair.left, pair.right, with), pair.truth, 1.0).bad_rate;
  const double bad_without =
      evaluateDisparity(computeBtDisparity(pair.left, pair.right, without), pair.truth, 1.0).bad_rate;
  std::printf("post-processing: bad %.4f with, %.4f without\n", bad_with, bad_without);
  EXPECT_LE(bad_with, bad_without + 1e-9);
}

// ---------------------------------------------------------------------------------------
// The real Middlebury Aloe pair (../shared/data/opencv-samples/README.md): GT value =
// disparity in px at full size (1282 x 1110, up to 211); at half size the values halve.

struct AloeHalf {
  cv::Mat left, right, truth;
};

const AloeHalf& aloeHalf() {
  static const AloeHalf aloe = [] {
    const auto dir = test::sharedDataDir() / "opencv-samples";
    AloeHalf result;
    const cv::Mat left = cv::imread((dir / "aloeL.jpg").string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread((dir / "aloeR.jpg").string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat truth = cv::imread((dir / "aloeGT.png").string(), cv::IMREAD_UNCHANGED);
    if (left.empty() || right.empty() || truth.empty()) return result;
    cv::resize(left, result.left, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    cv::resize(right, result.right, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    cv::resize(truth, result.truth, result.left.size(), 0, 0, cv::INTER_NEAREST);
    return result;
  }();
  return aloe;
}

TEST(DisparityAloe, BirchfieldTomasiAndSgbmBadPixelRatesAtHalfSize) {
  const AloeHalf& aloe = aloeHalf();
  ASSERT_FALSE(aloe.left.empty()) << "Aloe images missing in " << test::sharedDataDir();
  ASSERT_EQ(aloe.left.size(), cv::Size(641, 555));
  BtStereoParameters p;
  p.max_disparity = 111;  // GT reaches 211 / 2
  const auto bt = makeBtMatcher(p);
  const auto sgbm = makeSgbmMatcher(111);
  const DisparityAccuracy bt_accuracy = evaluateDisparity(bt->compute(aloe.left, aloe.right), aloe.truth, 0.5);
  const DisparityAccuracy sgbm_accuracy = evaluateDisparity(sgbm->compute(aloe.left, aloe.right), aloe.truth, 0.5);
  std::printf("Aloe half size, share of known pixels off by > 1 px (no estimate counts as off):\n");
  std::printf("  BT-DP: %.4f (density %.3f; %.4f of the estimated)\n", bt_accuracy.bad_rate, bt_accuracy.density,
              bt_accuracy.bad_rate_estimated);
  std::printf("  SGBM:  %.4f (density %.3f; %.4f of the estimated)\n", sgbm_accuracy.bad_rate, sgbm_accuracy.density,
              sgbm_accuracy.bad_rate_estimated);
  // Measured 2026-12-13: BT 0.0764 (density 1.000), SGBM 0.3056 (density 0.730, 0.0486 of the estimated).
  EXPECT_LE(bt_accuracy.bad_rate, 0.080);
  EXPECT_GE(bt_accuracy.density, 0.99);
  EXPECT_LE(sgbm_accuracy.bad_rate_estimated, 0.055);
  // The target (BT <= 1.5 x SGBM) on all known pixels.
  EXPECT_LE(bt_accuracy.bad_rate, 1.5 * sgbm_accuracy.bad_rate);
}

// Ground truth kept only where `estimate` has a value: the other matcher is then scored on
// exactly the pixels this one estimated.
cv::Mat truthWhereEstimated(const cv::Mat& truth, const cv::Mat& estimate) {
  cv::Mat masked = truth.clone();
  masked.setTo(cv::Scalar(0), estimate == 0);
  return masked;
}

// The strict form of the target: SGBM leaves a quarter of Aloe unestimated (occlusions,
// weak texture, its left-right and uniqueness checks), so BT-DP is scored on the same
// pixels SGBM estimated, against SGBM's rate on them.
TEST(DisparityAloe, BirchfieldTomasiWithinOneAndAHalfOfSgbmOnSgbmsEstimates) {
  const AloeHalf& aloe = aloeHalf();
  ASSERT_FALSE(aloe.left.empty());
  BtStereoParameters p;
  p.max_disparity = 111;
  const cv::Mat bt_disparity = makeBtMatcher(p)->compute(aloe.left, aloe.right);
  const cv::Mat sgbm_disparity = makeSgbmMatcher(111)->compute(aloe.left, aloe.right);
  const cv::Mat sgbm_pixels = truthWhereEstimated(aloe.truth, sgbm_disparity);
  const DisparityAccuracy bt = evaluateDisparity(bt_disparity, sgbm_pixels, 0.5);
  const DisparityAccuracy sgbm = evaluateDisparity(sgbm_disparity, sgbm_pixels, 0.5);
  std::printf("Aloe half size, on the %lld pixels SGBM estimated: BT-DP %.4f (density %.3f), SGBM %.4f\n", bt.known,
              bt.bad_rate, bt.density, sgbm.bad_rate);
  // Measured 2026-12-13: BT 0.0465 (density 1.000) vs SGBM 0.0486 on 250,731 pixels.
  EXPECT_EQ(sgbm.unestimated, 0);
  EXPECT_GE(bt.density, 0.99);
  EXPECT_LE(bt.bad_rate, 0.050);
  EXPECT_LE(bt.bad_rate, 1.5 * sgbm.bad_rate);
}

// Each matcher on its own estimates: BT-DP without occlusion filling leaves its left-occluded
// pixels unknown (and, with the left-right check, the matches the right-reference pass does
// not confirm), as SGBM leaves what its checks reject.
TEST(DisparityAloe, UnfilledBirchfieldTomasiAgainstSgbmEachOnItsOwnEstimates) {
  const AloeHalf& aloe = aloeHalf();
  ASSERT_FALSE(aloe.left.empty());
  BtStereoParameters p;
  p.max_disparity = 111;
  p.fill_occlusions = false;
  const DisparityAccuracy bt = evaluateDisparity(computeBtDisparity(aloe.left, aloe.right, p), aloe.truth, 0.5);
  p.left_right_check = true;
  const DisparityAccuracy checked = evaluateDisparity(computeBtDisparity(aloe.left, aloe.right, p), aloe.truth, 0.5);
  const DisparityAccuracy sgbm =
      evaluateDisparity(makeSgbmMatcher(111)->compute(aloe.left, aloe.right), aloe.truth, 0.5);
  std::printf(
      "Aloe half size, own estimates: BT-DP unfilled %.4f (density %.3f), + left-right check %.4f (density "
      "%.3f), SGBM %.4f (density %.3f)\n",
      bt.bad_rate_estimated, bt.density, checked.bad_rate_estimated, checked.density, sgbm.bad_rate_estimated,
      sgbm.density);
  // Measured 2026-12-13: 0.0367 (0.862), 0.0300 (0.851), SGBM 0.0486 (0.730).
  EXPECT_LE(bt.bad_rate_estimated, 0.040);
  EXPECT_GE(bt.density, 0.84);
  EXPECT_LE(checked.bad_rate_estimated, 0.033);
  EXPECT_GE(checked.density, 0.83);
  EXPECT_LT(checked.bad_rate_estimated, bt.bad_rate_estimated);  // the check removes more bad than good
  EXPECT_GT(checked.density, sgbm.density);
  EXPECT_LE(checked.bad_rate_estimated, 1.5 * sgbm.bad_rate_estimated);
}

// ---------------------------------------------------------------------------------------
// The common interface and helpers

TEST(Disparity, MethodNamesRoundTripAndUnknownNamesAreErrors) {
  EXPECT_EQ(disparityMethodFromString("bt").value(), DisparityMethod::kBirchfieldTomasi);
  EXPECT_EQ(disparityMethodFromString("sgbm").value(), DisparityMethod::kSgbm);
  EXPECT_EQ(toString(DisparityMethod::kSgbm), "sgbm");
  EXPECT_THAT(disparityMethodFromString("bm").message(), HasSubstr("'bm' (choose bt or sgbm)"));
}

TEST(Disparity, SgbmBehindTheSameInterfaceFindsTheShift) {
  const int shift = 9;
  const cv::Mat wide = texture(256 + shift, 96);
  const cv::Mat left = wide(cv::Rect(0, 0, 256, 96)).clone();
  const cv::Mat right = wide(cv::Rect(shift, 0, 256, 96)).clone();
  const auto sgbm = makeSgbmMatcher(31);
  EXPECT_EQ(sgbm->method(), DisparityMethod::kSgbm);
  EXPECT_EQ(sgbm->maxDisparity(), 31);
  const cv::Mat disparity = sgbm->compute(left, right);
  ASSERT_EQ(disparity.type(), CV_16UC1);
  const std::optional<double> centre = medianDisparity(disparity, cv::Rect(100, 30, 40, 40));
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(*centre, shift, 0.25);
  EXPECT_THROW((void)sgbm->compute(left, texture(255, 96)), ContractError);
  EXPECT_THROW((void)makeSgbmMatcher(0), ContractError);
  SgbmParameters bad;
  bad.block_size = 4;
  EXPECT_THAT(bad.validate().message(), HasSubstr("block_size"));
  EXPECT_THROW((void)makeSgbmMatcher(31, bad), ContractError);
  BtStereoParameters bad_bt;
  bad_bt.cost_window = 2;
  EXPECT_THROW((void)makeBtMatcher(bad_bt), ContractError);
}

TEST(Disparity, EvaluateCountsUnknownAsBadAndReportsDensity) {
  cv::Mat truth(2, 4, CV_8U, cv::Scalar(10));
  truth.at<std::uint8_t>(0, 0) = 0;  // unknown ground truth: ignored
  cv::Mat estimate(2, 4, CV_16U, cv::Scalar(10 * 16));
  estimate.at<std::uint16_t>(0, 1) = 0;            // no estimate
  estimate.at<std::uint16_t>(0, 2) = 11 * 16 + 1;  // off by 1.06 px
  estimate.at<std::uint16_t>(0, 3) = 11 * 16;      // off by exactly 1 px: good
  const DisparityAccuracy a = evaluateDisparity(estimate, truth, 1.0, 1.0);
  EXPECT_EQ(a.known, 7);
  EXPECT_EQ(a.bad, 2);
  EXPECT_EQ(a.unestimated, 1);
  EXPECT_DOUBLE_EQ(a.bad_rate, 2.0 / 7.0);
  EXPECT_DOUBLE_EQ(a.bad_rate_estimated, 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(a.density, 6.0 / 7.0);
  EXPECT_THROW((void)evaluateDisparity(estimate, truth, 0.0), ContractError);
  EXPECT_THROW((void)evaluateDisparity(estimate, truth(cv::Rect(0, 0, 3, 2)), 1.0), ContractError);
}

TEST(Disparity, DisplayHelpers) {
  cv::Mat disparity(10, 10, CV_16U, cv::Scalar(0));
  disparity(cv::Rect(0, 0, 10, 5)).setTo(cv::Scalar(32 * 16));
  const cv::Mat colour = colourizeDisparity(disparity, 64);
  ASSERT_EQ(colour.type(), CV_8UC3);
  EXPECT_EQ(colour.at<cv::Vec3b>(8, 8), cv::Vec3b(0, 0, 0));  // unknown stays black
  EXPECT_NE(colour.at<cv::Vec3b>(2, 2), cv::Vec3b(0, 0, 0));
  EXPECT_DOUBLE_EQ(medianDisparity(disparity, cv::Rect(0, 0, 10, 6)).value(), 32.0);
  EXPECT_FALSE(medianDisparity(disparity, cv::Rect(0, 6, 10, 4)).has_value());   // all unknown
  EXPECT_FALSE(medianDisparity(disparity, cv::Rect(20, 20, 5, 5)).has_value());  // outside
}

}  // namespace
}  // namespace seampilot
