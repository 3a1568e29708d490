#include "seampilot/robot/crc16.h"

#include <array>

namespace seampilot::robot {
namespace {

constexpr std::array<std::uint16_t, 256> makeTable() {
  std::array<std::uint16_t, 256> table{};
  for (std::uint16_t byte = 0; byte < 256; ++byte) {
    std::uint16_t crc = byte;
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 1u) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001u) : crc >> 1;
    table[byte] = crc;
  }
  return table;
}

constexpr auto kTable = makeTable();

}  // namespace

std::uint16_t crc16Arc(std::span<const std::uint8_t> bytes, std::uint16_t initial) {
  std::uint16_t crc = initial;
  for (std::uint8_t byte : bytes) crc = static_cast<std::uint16_t>((crc >> 8) ^ kTable[(crc ^ byte) & 0xFFu]);
  return crc;
}

}  // namespace seampilot::robot
