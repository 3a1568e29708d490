// Rounding without a library call, private to seampilot_core: std::lround is not inlined
// (it may set errno), and the correspondence rounds a few positions per seam pixel.
#pragma once

namespace seampilot::detail {

// Nearest integer, halves away from zero, as std::lround for finite values well inside the
// long range, except just below a half (x + 0.5 rounding up to the next integer, e.g.
// 0.49999999999999994 gives 1): irrelevant for the pixel positions it rounds.
inline long roundToLong(double x) {
  return static_cast<long>(x < 0 ? x - 0.5 : x + 0.5);
}

}  // namespace seampilot::detail
