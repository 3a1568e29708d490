#include "seampilot/core/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace seampilot {
namespace {

using ::testing::HasSubstr;

TEST(Error, CheckThrowsWithFileAndLine) {
  try {
    SP_CHECK_GT(1, 2, "one must exceed two");
    FAIL() << "no throw";
  } catch (const ContractError& error) {
    EXPECT_THAT(error.what(), HasSubstr("error_test.cpp:"));
    EXPECT_THAT(error.what(), HasSubstr("one must exceed two"));
    EXPECT_THAT(error.what(), HasSubstr("(1 vs 2)"));
  }
  EXPECT_NO_THROW(SP_CHECK_LE(1, 2));
}

TEST(Error, ResultHoldsAValueOrAStatus) {
  Result<int> good = 5;
  ASSERT_TRUE(good);
  EXPECT_EQ(*good, 5);
  EXPECT_TRUE(good.status().isOk());
  Result<int> bad = Status::error("file.yml: key 'b': must be > 0");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.message(), "file.yml: key 'b': must be > 0");
  EXPECT_THROW((void)bad.value(), ContractError);
  EXPECT_THROW(Result<int>{Status::ok()}, ContractError);
}

}  // namespace
}  // namespace seampilot
