// Scanning sparse 8-bit rows (edge images, masks, thinning buffers), private to
// seampilot_core: most bytes are zero, so empty runs are skipped a word at a time.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>

namespace seampilot::detail {

// The first x in [x, end) with row[x] != 0, or end. Reads only row[x .. end).
inline int nextSetByte(const std::uint8_t* row, int x, int end) {
  if (x < end && row[x] != 0) return x;  // inside a run of set bytes (thinning's foreground)
  while (x + 32 <= end) {
    std::uint64_t words[4];
    std::memcpy(words, row + x, sizeof words);
    if ((words[0] | words[1] | words[2] | words[3]) != 0) break;
    x += 32;
  }
  while (x + 8 <= end) {
    std::uint64_t word;
    std::memcpy(&word, row + x, sizeof word);
    if (word != 0) {
      // The first set byte is the word's lowest on a little-endian machine.
      if constexpr (std::endian::native == std::endian::little) return x + std::countr_zero(word) / 8;
      break;
    }
    x += 8;
  }
  while (x < end && row[x] == 0) ++x;
  return x;
}

}  // namespace seampilot::detail
