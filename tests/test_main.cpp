// Shared test main: every test starts with the same random seed and a clean temp folder.
#include <gtest/gtest.h>

#include "test_support.h"

namespace seampilot::test {
void resetTempDir();
}

namespace {
class SeedAndCleanListener : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override { seampilot::test::rng().seed(20261213); }
  void OnTestEnd(const ::testing::TestInfo&) override { seampilot::test::resetTempDir(); }
};
}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new SeedAndCleanListener);
  return RUN_ALL_TESTS();
}
