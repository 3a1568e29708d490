// CRC-16/ARC as DDCMP uses it: polynomial 0x8005 reflected (0xA001), initial value 0,
// sent low byte first. Running it over a block followed by its CRC leaves 0.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace seampilot::robot {

std::uint16_t crc16Arc(std::span<const std::uint8_t> bytes, std::uint16_t initial = 0);

}  // namespace seampilot::robot
