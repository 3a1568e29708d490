// Shared test helpers: a per-test seeded random generator, Eigen comparisons, paths.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <filesystem>
#include <random>
#include <string>

namespace seampilot::test {

// Reseeded to the same value before every test, so a failure repeats.
std::mt19937_64& rng();
double uniform(double low, double high);
double gaussian(double sigma);

std::filesystem::path sourceDir();
std::filesystem::path sharedDataDir();  // ../shared/data next to the checkout
// A fresh empty folder for this test, removed at the end of the test.
std::filesystem::path tempDir();

template <typename A, typename B>
::testing::AssertionResult matricesNear(const Eigen::MatrixBase<A>& actual, const Eigen::MatrixBase<B>& expected,
                                        double tolerance) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure() << "shape " << actual.rows() << "x" << actual.cols() << " vs "
                                         << expected.rows() << "x" << expected.cols();
  }
  const double error = (actual - expected).cwiseAbs().maxCoeff();
  if (error <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max abs difference " << error << " > " << tolerance << "\nactual:\n"
                                       << actual << "\nexpected:\n"
                                       << expected;
}

}  // namespace seampilot::test

#define EXPECT_MATRIX_NEAR(actual, expected, tolerance) \
  EXPECT_TRUE(::seampilot::test::matricesNear((actual), (expected), (tolerance)))
