// The hot loops of bt_stereo.cpp, written once against a small vector interface and
// compiled twice there: on OpenCV's 128-bit universal intrinsics (SSE2 / NEON baseline) and
// on 256-bit AVX2 (selected at run time). Included inside a namespace that provides:
//   VS (kN int16 lanes), VU (2 kN uint8 lanes), loadS/storeS/setS, addSat/subSat (saturating),
//   minS, lessS/greaterS (all-ones masks), andS/orS, selectS(mask, a, b), storeCodes (kN
//   int8), reduceMin, suffixMin (lane i = min of lanes >= i), shiftDownOne (lane i = lane i + 1,
//   the top one filled), broadcastFirstLane, loadU/setU, subSatU,
//   maxU/minU, expandU (low and high kN lanes to int16).
// Everything is integer arithmetic in the same order on both widths, so the two compilations
// give bit-identical disparities (tested).

// BT dissimilarity for all (x, d) of one row, raw[x * lanes_total + d] (x 2, so that the
// penalties' scale is the same with and without the gradient term), plus the same on the
// gradient rows when given, 2 kN disparities per vector in 8-bit saturating arithmetic.
// Expects the range tables (rangeTables) already filled.
inline VU rowDissimilarity(const std::uint8_t* tables, std::size_t stride, int x, int k) {
  const VU l = setU(tables[x]);
  const VU lmin = setU(tables[stride + x]);
  const VU lmax = setU(tables[2 * stride + x]);
  const VU r = loadU(tables + 3 * stride + k);
  const VU rmin = loadU(tables + 4 * stride + k);
  const VU rmax = loadU(tables + 5 * stride + k);
  // Saturating u8 subtraction is max(a - b, 0).
  const VU left_to_right = maxU(subSatU(l, rmax), subSatU(rmin, l));
  const VU right_to_left = maxU(subSatU(r, lmax), subSatU(lmin, r));
  return minU(left_to_right, right_to_left);
}

void rowCostKernel(bool with_gradient, int disparities, RowWorkspace& ws) {
  const int w = ws.width;
  const int lt = ws.lanes_total;
  const std::uint8_t* t = ws.tables.data();
  const std::size_t stride = ws.table_stride;
  const std::int16_t invalid = with_gradient ? 2 * kInvalidRawCost : kInvalidRawCost;
  for (int x = 0; x < w; ++x) {
    const int k0 = w - 1 - x;  // right pixel x - d sits at reversed index k0 + d
    std::int16_t* out = ws.raw.data() + std::size_t(x) * lt;
    for (int d = 0; d < lt; d += 2 * kN) {
      VS low, high;
      expandU(rowDissimilarity(t, stride, x, k0 + d), low, high);
      if (with_gradient) {
        VS gradient_low, gradient_high;
        expandU(rowDissimilarity(t + 6 * stride, stride, x, k0 + d), gradient_low, gradient_high);
        low = addSat(low, gradient_low);
        high = addSat(high, gradient_high);
      }
      storeS(out + d, addSat(low, low));
      if (d + kN < lt) storeS(out + d + kN, addSat(high, high));
    }
    // Outside the right image (d > x) or beyond the searched range.
    for (int d = std::min(x + 1, lt); d < lt; ++d) out[d] = invalid;
    for (int d = disparities; d < std::min(x + 1, lt); ++d) out[d] = invalid;
  }
}

// The DP's forward pass over one row's cost (ws.cost) into ws.m_store and ws.choices; the
// traceback (traceRow) is shared.
void matchRowKernel(int disparities, int occlusion_penalty, int match_reward, int slant_penalty, RowWorkspace& ws) {
  const int w = ws.width;
  const int lt = ws.lanes_total;
  const std::int16_t* cost = ws.cost.data();
  std::int16_t* m_store = ws.m_store.data() + kPad;
  std::int8_t* choices = ws.choices.data();
  const VS occlusion = setS(std::int16_t(occlusion_penalty));
  const VS reward = setS(std::int16_t(match_reward));
  const VS zero = setS(0);
  const VS one = setS(1);
  const VS two = setS(2);
  const VS three = setS(3);
  const VS four = setS(4);
  const VS eight = setS(8);
  const VS slant = setS(std::int16_t(slant_penalty));
  const VS infinity = setS(kInf);
  const std::int16_t* invalid = ws.invalid.data();
  alignas(32) std::int16_t mask[kN] = {};
  mask[0] = -1;
  const VS first_lane = loadS(mask);
  mask[0] = 0;
  mask[kN - 1] = -1;
  const VS last_lane = loadS(mask);

  // Column 0: only (0, 0) matches; the gap state (0, 0) is the left border (free).
  std::fill(ws.g_prev.begin(), ws.g_prev.end(), kInf);
  std::fill(ws.g_cur.begin(), ws.g_cur.end(), kInf);
  for (int d = 0; d < lt; ++d) m_store[d] = kInf;
  m_store[0] = std::int16_t(cost[0] - match_reward);
  std::int16_t* g_prev = ws.g_prev.data() + kPad;  // g_prev[-1] is a padding cell (kInf)
  std::int16_t* g_cur = ws.g_cur.data() + kPad;
  g_prev[0] = 0;
  std::fill(choices, choices + lt, std::int8_t(0));
  std::int16_t previous_min = m_store[0];

  for (int x = 1; x < w; ++x) {
    const std::int16_t* m_previous = m_store + std::size_t(x - 1) * lt;
    std::int16_t* m_current = m_store + std::size_t(x) * lt;
    const std::int16_t* cost_x = cost + std::size_t(x) * lt;
    std::int8_t* choice_x = choices + std::size_t(x) * lt;
    // Right occlusion into (x, d) from (x - 1, d') for any d' > d: suffix minima of the previous
    // column plus the gradient rule at right pixel x - d'. The vectors run from the top
    // disparities down: each one's in-vector suffix minima, moved down one lane, against the
    // carried minimum of the vectors above (kept in a register: no store and unaligned reload).
    const std::int16_t* penalty = ws.right_penalty_rev.data() + (w - 1 - x);
    const VS gap_end_penalty = setS(ws.left_gradient[x - 1] ? 0 : kForbidden);
    // Costs stay near zero (int16 saturation only ever touches hopeless cells): the previous
    // column's minimum is subtracted on the way.
    const VS shift = setS(previous_min);
    const std::int16_t* invalid_x = invalid + std::size_t(std::min(x, lt)) * lt;
    VS minimum = infinity;
    VS above = infinity;  // suffix minimum of the vectors above this one
    for (int d = lt - kN; d >= 0; d -= kN) {
      const VS from_match = loadS(m_previous + d);
      const VS own = suffixMin(addSat(from_match, loadS(penalty + d)), infinity);
      const VS from_right = addSat(minS(shiftDownOne(own, infinity), above), occlusion);
      above = minS(above, broadcastFirstLane(own));
      const VS gap_previous = loadS(g_prev + d - 1);  // G[x - 1][d - 1]
      const VS from_gap = addSat(gap_previous, gap_end_penalty);
      VS from_lower = loadS(m_previous + d - 1);
      VS from_higher = loadS(m_previous + d + 1);
      if (d == 0) from_lower = selectS(first_lane, infinity, from_lower);         // no disparity -1
      if (d == lt - kN) from_higher = selectS(last_lane, infinity, from_higher);  // nor lanes_total
      const VS slant_from_higher = lessS(from_higher, from_lower);
      const VS from_slant = addSat(minS(from_lower, from_higher), slant);
      const VS use_gap = lessS(from_gap, from_match);
      VS best = minS(from_match, from_gap);
      const VS use_right = lessS(from_right, best);
      best = minS(best, from_right);
      const VS use_slant = lessS(from_slant, best);
      best = minS(best, from_slant);
      const VS cell_cost = addSat(loadS(cost_x + d), loadS(invalid_x + d));
      const VS match = addSat(subSat(best, shift), subSat(cell_cost, reward));
      storeS(m_current + d, match);
      minimum = minS(minimum, match);
      // Gap at left pixel x: opened after the match (x - 1, d) or extended from (x - 1, d - 1).
      const VS opened = addSat(from_match, occlusion);
      const VS extend = greaterS(opened, gap_previous);
      storeS(g_cur + d, subSat(minS(opened, gap_previous), shift));
      const VS code = orS(selectS(use_slant, orS(three, andS(slant_from_higher, eight)),
                                  selectS(use_right, two, selectS(use_gap, one, zero))),
                          andS(extend, four));
      storeCodes(choice_x + d, code);
    }
    // The left border gap (d == x: no right pixel matched yet) needs no intensity gradient.
    std::int16_t column_min = reduceMin(minimum);
    if (x < lt && x < disparities) {
      const int border = int(g_prev[x - 1]) - previous_min;
      const int cell_cost = std::min<int>(int(cost_x[x]) + invalid_x[x], kInf);
      const int best_without = int(m_current[x]) - cell_cost + match_reward;
      if (border < best_without) {
        m_current[x] = std::int16_t(std::clamp(border + cell_cost - match_reward, -int(kInf), int(kInf)));
        choice_x[x] = std::int8_t((choice_x[x] & kGapExtended) | kFromGap);
        column_min = std::min(column_min, m_current[x]);
      }
    }
    previous_min = column_min;
    std::swap(g_prev, g_cur);
  }
}
