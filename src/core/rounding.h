// Rounding without a library call, private to seampilot_core: std::lround is not inlined
// (it may set errno), and the correspondence rounds a few positions per seam pixel.
#pragma once

namespace seampilot::detail {

// Nearest integer, halves away from zero, as std::lround for the finite pixel positions
// it is used on.
inline long roundToLong(double x) {
  return static_cast<long>(x < 0 ? x - 0.5 : x + 0.5);
}

}  // namespace seampilot::detail
