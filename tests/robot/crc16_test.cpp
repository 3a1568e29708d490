#include "seampilot/robot/crc16.h"

#include <gtest/gtest.h>

#include <string_view>
#include <vector>

namespace seampilot::robot {
namespace {

std::uint16_t crcOf(std::vector<std::uint8_t> bytes) {
  return crc16Arc(bytes);
}

TEST(Crc16, CheckValueOf123456789) {
  constexpr std::string_view kText = "123456789";
  std::vector<std::uint8_t> bytes(kText.begin(), kText.end());
  EXPECT_EQ(crc16Arc(bytes), 0xBB3D);
}

// Control messages from ../shared/notes/puma-link.md: the last two bytes are the CRC of
// the first six, low byte first.
TEST(Crc16, DdcmpControlMessageVectors) {
  EXPECT_EQ(crcOf({0x05, 0x06, 0xC0, 0x00, 0x00, 0x01}), 0x9575);  // STRT
  EXPECT_EQ(crcOf({0x05, 0x07, 0xC0, 0x00, 0x00, 0x01}), 0x5548);  // STACK
  EXPECT_EQ(crcOf({0x05, 0x01, 0x00, 0x01, 0x00, 0x01}), 0x95AD);  // ACK, RESP = 1
}

TEST(Crc16, RunningOverMessageAndCrcLeavesZero) {
  EXPECT_EQ(crcOf({0x05, 0x06, 0xC0, 0x00, 0x00, 0x01, 0x75, 0x95}), 0);
  EXPECT_EQ(crcOf({0x05, 0x07, 0xC0, 0x00, 0x00, 0x01, 0x48, 0x55}), 0);
}

TEST(Crc16, EmptyInputIsInitialValue) {
  EXPECT_EQ(crc16Arc({}), 0);
  EXPECT_EQ(crc16Arc({}, 0x1234), 0x1234);
}

}  // namespace
}  // namespace seampilot::robot
