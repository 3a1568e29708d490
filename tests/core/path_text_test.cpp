// The path writers' number formatting: appendFixed must write exactly what std::to_chars
// (printf's "%.*f") writes, including the cases its integer fast path hands back.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "seampilot/core/path_io.h"

namespace seampilot {
namespace {

std::string reference(double value, int decimals) {
  char buffer[400];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  if (error != std::errc()) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
  return std::string(buffer, end);
}

std::string written(double value, int decimals) {
  std::string out = "x";  // appends, never replaces
  appendFixed(out, value, decimals);
  return out.substr(1);
}

TEST(PathText, FixedMatchesToCharsOnEdgeCases) {
  const double cases[] = {0.0,
                          -0.0,
                          1e-9,
                          -1e-9,
                          0.5,
                          1.5,
                          2.5,
                          -2.5,
                          0.125,
                          0.375,
                          1.00005,
                          -1.00005,
                          0.00005,
                          0.00015,
                          123.45675,
                          999.99995,
                          -999.99995,
                          1e9 - 1,
                          1e9,
                          -1e9,
                          1e15,
                          4503599627370496.5,
                          std::numeric_limits<double>::max(),
                          std::numeric_limits<double>::lowest(),
                          std::numeric_limits<double>::denorm_min(),
                          std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity(),
                          std::numeric_limits<double>::quiet_NaN()};
  for (double value : cases) {
    for (int decimals = 0; decimals <= 8; ++decimals) {
      EXPECT_EQ(written(value, decimals), reference(value, decimals)) << value << " with " << decimals;
    }
  }
}

// Values like the path's (mm and degrees), values on the rounding boundaries of 3 and 4
// decimals and their neighbours one ulp away, and values over many magnitudes.
TEST(PathText, FixedMatchesToCharsOnMillionsOfValues) {
  std::mt19937_64 random(20261220);
  std::uniform_real_distribution<double> millimetres(-2000.0, 2000.0);
  std::uniform_int_distribution<long> ticks(-20'000'000, 20'000'000);
  std::uniform_real_distribution<double> exponent(-12.0, 12.0);
  size_t compared = 0, differing = 0;
  auto check = [&](double value, int decimals) {
    ++compared;
    if (written(value, decimals) != reference(value, decimals)) {
      if (++differing <= 10) ADD_FAILURE() << value << " with " << decimals << ": " << written(value, decimals);
    }
  };
  for (int k = 0; k < 300'000; ++k) {
    for (int decimals : {1, 3, 4}) check(millimetres(random), decimals);
    // Halfway between two 4-decimal numbers, and one ulp either side.
    const double half = (static_cast<double>(ticks(random)) + 0.5) / 1e4;
    for (double value : {half, std::nextafter(half, -1e300), std::nextafter(half, 1e300)}) {
      check(value, 4);
      check(value, 3);
    }
    const double wide = std::pow(10.0, exponent(random)) * (k % 2 ? 1 : -1);
    for (int decimals : {0, 2, 4, 6}) check(wide, decimals);
  }
  EXPECT_EQ(differing, 0u) << "of " << compared;
  EXPECT_GT(compared, 3'000'000u);
}

}  // namespace
}  // namespace seampilot
