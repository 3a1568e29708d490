#include "seampilot/core/subpixel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace seampilot {
namespace {

// One 32-bit float row of 64 samples: the pixel average of `intensity` (an anti-aliased
// scene, 16 samples a pixel), repeated on 3 rows.
cv::Mat1f rowImage(const std::function<double(double)>& intensity) {
  cv::Mat1f image(3, 64);
  for (int x = 0; x < image.cols; ++x) {
    double sum = 0;
    for (int s = 0; s < 16; ++s) sum += intensity(x - 0.5 + (s + 0.5) / 16.0);
    for (int y = 0; y < image.rows; ++y) image(y, x) = static_cast<float>(sum / 16.0);
  }
  return image;
}

double step(double x, double at, double low, double high) {
  return x < at ? low : high;
}

// A dark line of `width` px centred on `centre`, `depth` grey levels below the sides.
double line(double x, double centre, double width, double left_side, double right_side, double depth) {
  const double side = x < centre ? left_side : right_side;
  return std::abs(x - centre) < width / 2 ? std::min(left_side, right_side) - depth : side;
}

TEST(Subpixel, StepPositionAndStrength) {
  for (double at : {30.0, 30.25, 30.5, 30.8}) {
    const auto strong =
        measureAlongRow(rowImage([&](double x) { return step(x, at, 60, 160); }), 1, 30, SeamProfile::kStep);
    const auto weak =
        measureAlongRow(rowImage([&](double x) { return step(x, at, 60, 110); }), 1, 30, SeamProfile::kStep);
    ASSERT_TRUE(strong && weak) << at;
    EXPECT_NEAR(strong->position, at, 0.05) << at;
    EXPECT_NEAR(weak->position, at, 0.05) << at;
    // A 100-level step smoothed with sigma 1 px (and the pixel's box): its gradient peaks at
    // 100 / (sqrt(2 pi) 1.04) = 38 levels per px; the central difference over 2 px reads
    // less (32 at the peak's sample, wherever the step is within it).
    EXPECT_GT(strong->strength, 25.0) << at;
    EXPECT_LT(strong->strength, 38.5) << at;
    // Strength is proportional to the contrast: half the step, half the strength.
    EXPECT_NEAR(weak->strength / strong->strength, 0.5, 1e-5) << at;
    const auto position =
        refineAlongRow(rowImage([&](double x) { return step(x, at, 60, 160); }), 1, 30, SeamProfile::kStep);
    ASSERT_TRUE(position);
    EXPECT_DOUBLE_EQ(*position, strong->position);
  }
}

TEST(Subpixel, LineStrengthIsItsWeakerFlank) {
  // A 4 px dark line between sides of 150 and 150 + 60: the left flank (150 -> 50) is
  // weaker than the right one (50 -> 210).
  const double centre = 31.3;
  const auto even = measureAlongRow(rowImage([&](double x) { return line(x, centre, 4, 150, 150, 100); }), 1, 31,
                                    SeamProfile::kDarkLine);
  const auto uneven = measureAlongRow(rowImage([&](double x) { return line(x, centre, 4, 150, 210, 100); }), 1, 31,
                                      SeamProfile::kDarkLine);
  const auto faint = measureAlongRow(rowImage([&](double x) { return line(x, centre, 4, 150, 150, 25); }), 1, 31,
                                     SeamProfile::kDarkLine);
  ASSERT_TRUE(even && uneven && faint);
  EXPECT_NEAR(even->position, centre, 0.05);
  EXPECT_NEAR(faint->position, centre, 0.05);
  EXPECT_NEAR(uneven->strength, even->strength, 0.02 * even->strength);
  EXPECT_NEAR(faint->strength / even->strength, 0.25, 1e-5);
  // Along a column the same profile gives the same answer.
  const auto along_column = measureAlongColumn(
      rowImage([&](double x) { return line(x, centre, 4, 150, 150, 100); }).t(), 1, 31, SeamProfile::kDarkLine);
  ASSERT_TRUE(along_column);
  EXPECT_DOUBLE_EQ(along_column->position, even->position);
  EXPECT_DOUBLE_EQ(along_column->strength, even->strength);
}

TEST(Subpixel, NoFeatureOnAFlatProfile) {
  const cv::Mat1f flat = rowImage([](double) { return 120.0; });
  EXPECT_FALSE(measureAlongRow(flat, 1, 30, SeamProfile::kStep));
  EXPECT_FALSE(measureAlongRow(flat, 1, 30, SeamProfile::kDarkLine));
}

}  // namespace
}  // namespace seampilot
