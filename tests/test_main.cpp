// Shared test main: every test starts with the same random seed and a clean temp folder.
#include <gtest/gtest.h>

#include <opencv2/core/utility.hpp>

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
#if defined(__SANITIZE_THREAD__)
  // OpenCV's parallel_for_ runs on TBB, which is not built with TSan: its hand-offs are
  // invisible to it and every parallel loop would look racy. Sequential OpenCV leaves the
  // reports to SeamPilot's own threads (docs/reliability.md).
  cv::setNumThreads(0);
#endif
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new SeedAndCleanListener);
  return RUN_ALL_TESTS();
}
