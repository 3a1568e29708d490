#include "seampilot/core/bt_stereo.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#if !CV_SIMD128
#error "bt_stereo.cpp needs OpenCV's 128-bit universal intrinsics (SSE2 / NEON)"
#endif

namespace seampilot {

Status BtStereoParameters::validate() const {
  if (max_disparity < 1 || max_disparity > 1023) {
    return Status::error(detail::concat("max_disparity must be in [1, 1023], got ", max_disparity));
  }
  if (occlusion_penalty < 0 || occlusion_penalty > 255) {
    return Status::error(detail::concat("occlusion_penalty must be in [0, 255], got ", occlusion_penalty));
  }
  if (match_reward < 0 || match_reward > 255) {
    return Status::error(detail::concat("match_reward must be in [0, 255], got ", match_reward));
  }
  if (reliability_threshold < 1) {
    return Status::error(detail::concat("reliability_threshold must be >= 1, got ", reliability_threshold));
  }
  if (reliability_buffer_factor < 0 || reliability_buffer_factor > 100) {
    return Status::error(
        detail::concat("reliability_buffer_factor must be in [0, 100] (percent), got ", reliability_buffer_factor));
  }
  if (slant_penalty < 0 || slant_penalty > 255) {
    return Status::error(detail::concat("slant_penalty must be in [0, 255], got ", slant_penalty));
  }
  if (cost_window < 1 || cost_window > 7 || cost_window % 2 == 0) {
    return Status::error(detail::concat("cost_window must be 1, 3, 5 or 7, got ", cost_window));
  }
  if (gradient_cost && cost_window > 5) {
    return Status::error(detail::concat("cost_window must be <= 5 with gradient_cost, got ", cost_window));
  }
  if (median_size != 0 && median_size != 3 && median_size != 5) {
    return Status::error(detail::concat("median_size must be 0, 3 or 5, got ", median_size));
  }
  return Status::ok();
}

double btDissimilarity(const unsigned char* left_row, const unsigned char* right_row, int width, int x_left,
                       int x_right) {
  SP_CHECK(left_row != nullptr && right_row != nullptr);
  SP_CHECK(x_left >= 0 && x_left < width && x_right >= 0 && x_right < width, "x_left ", x_left, " x_right ", x_right,
           " width ", width);
  auto at = [width](const unsigned char* row, int x) { return double(row[std::clamp(x, 0, width - 1)]); };
  // dbar(a in A, b in B): distance of A(a) to the range of B's linear interpolant on [b-1/2, b+1/2].
  auto dbar = [&](const unsigned char* a_row, int a, const unsigned char* b_row, int b) {
    const double centre = at(b_row, b);
    const double minus = 0.5 * (centre + at(b_row, b - 1));
    const double plus = 0.5 * (centre + at(b_row, b + 1));
    const double low = std::min({centre, minus, plus});
    const double high = std::max({centre, minus, plus});
    const double value = at(a_row, a);
    return std::max({0.0, value - high, low - value});
  };
  return std::min(dbar(left_row, x_left, right_row, x_right), dbar(right_row, x_right, left_row, x_left));
}

namespace {

using cv::v_int16x8;

constexpr int kLanes = v_int16x8::nlanes;      // 8
constexpr std::int16_t kInf = 30000;           // an impossible cell; saturating adds keep it there
constexpr std::int16_t kForbidden = 20000;     // a discontinuity without an intensity gradient
constexpr int kGradientThreshold = 5;          // BT's minimum variation over 3 pixels (grey levels)
constexpr std::int16_t kInvalidRawCost = 510;  // cost of a cell outside the right image before aggregation

// Everything one thread needs for a row; allocated once per stripe.
struct RowWorkspace {
  int width = 0;
  int lanes_total = 0;  // disparities padded to a multiple of kLanes
  int radius = 0;
  // Per-row intensity tables (rawRowCost), table_stride bytes each, padded for the loads.
  std::vector<std::uint8_t> tables;
  std::size_t table_stride = 0;
  std::vector<std::int16_t> raw;                // W x lanes_total
  std::vector<std::vector<std::int16_t>> ring;  // horizontal sums per virtual row
  std::vector<std::int16_t> cost;               // vertical sum of the ring
  std::vector<std::int16_t> m_store;            // DP match costs, W x lanes_total
  std::vector<std::int8_t> choices;             // W x lanes_total
  std::vector<std::int16_t> g_prev, g_cur;      // gap costs (1 leading pad vector)
  std::vector<std::int16_t> right_penalty_rev;  // 0 or kForbidden, index W-1-r
  std::vector<std::int16_t> suffix;             // suffix minima, lanes_total + 1
  std::vector<std::int16_t> block_min;          // per vector of suffix
  std::vector<std::uint8_t> left_gradient;      // per left x
  std::vector<std::int16_t> row_disparity;      // per left x, -1 unknown
  std::vector<std::int16_t> invalid;            // (lanes_total + 1) x lanes_total: kInf where d > x or d >= D
  std::vector<std::int16_t> incoming;           // horizontal sums of the row entering the vertical window

  RowWorkspace(int w, int disparities, int r) : width(w), radius(r) {
    // Disparities padded to whole vectors; the d +- 1 neighbours beyond the first and last
    // lane are masked in matchRow.
    lanes_total = (disparities + kLanes - 1) / kLanes * kLanes;
    const std::size_t cells = std::size_t(w) * lanes_total;
    table_stride = std::size_t(w + lanes_total + 2 * kLanes);
    tables.assign(12 * table_stride, 0);
    raw.resize(cells);
    ring.assign(r > 0 ? 2 * r + 1 : 0, std::vector<std::int16_t>(cells));
    cost.resize(cells);
    m_store.assign(cells + kLanes, kInf);  // one leading padding vector
    choices.resize(cells);
    g_prev.assign(lanes_total + kLanes, kInf);
    g_cur.assign(lanes_total + kLanes, kInf);
    right_penalty_rev.assign(w + lanes_total + kLanes, kForbidden);
    suffix.resize(lanes_total + 1);
    block_min.resize(lanes_total / kLanes);
    left_gradient.resize(w);
    row_disparity.resize(w);
    if (r > 0) incoming.resize(cells);
    invalid.assign(std::size_t(lanes_total + 1) * lanes_total, 0);
    for (int x = 0; x <= lanes_total; ++x) {
      for (int d = 0; d < lanes_total; ++d) {
        if (d > x || d >= disparities) invalid[std::size_t(x) * lanes_total + d] = kInf;
      }
    }
  }
};

// The intensity range of a row's linear interpolant around each pixel: [min, max] of the
// pixel and the half-way values to its neighbours (rounded down), for BT's dissimilarity.
void rangeTables(const std::uint8_t* row, int w, std::uint8_t* value, std::uint8_t* low, std::uint8_t* high,
                 bool reversed) {
  for (int i = 0; i < w; ++i) {
    const int c = row[i];
    const int minus = (c + row[std::max(i - 1, 0)]) >> 1;
    const int plus = (c + row[std::min(i + 1, w - 1)]) >> 1;
    const int k = reversed ? w - 1 - i : i;
    value[k] = std::uint8_t(c);
    low[k] = std::uint8_t(std::min({c, minus, plus}));
    high[k] = std::uint8_t(std::max({c, minus, plus}));
  }
}

// BT dissimilarity for all (x, d) of one row, raw[x * lanes_total + d] (x 2, so that the
// penalties' scale is the same with and without the gradient term), plus the same on the
// gradient rows when given. 16 disparities per 128-bit vector in 8-bit saturating arithmetic.
void rawRowCost(const std::uint8_t* left, const std::uint8_t* right, const std::uint8_t* gradient_left,
                const std::uint8_t* gradient_right, int disparities, RowWorkspace& ws) {
  const int w = ws.width;
  const int lt = ws.lanes_total;
  const bool with_gradient = gradient_left != nullptr;
  std::uint8_t* t = ws.tables.data();
  const std::size_t stride = ws.table_stride;
  // Tables: 0-2 left value/low/high, 3-5 right (reversed: index W-1-r), 6-11 the same for gradients.
  rangeTables(left, w, t, t + stride, t + 2 * stride, false);
  rangeTables(right, w, t + 3 * stride, t + 4 * stride, t + 5 * stride, true);
  if (with_gradient) {
    rangeTables(gradient_left, w, t + 6 * stride, t + 7 * stride, t + 8 * stride, false);
    rangeTables(gradient_right, w, t + 9 * stride, t + 10 * stride, t + 11 * stride, true);
  }
  auto dissimilarity = [&](const std::uint8_t* tables, int x, int k) {
    const cv::v_uint8x16 l = cv::v_setall_u8(tables[x]);
    const cv::v_uint8x16 lmin = cv::v_setall_u8(tables[stride + x]);
    const cv::v_uint8x16 lmax = cv::v_setall_u8(tables[2 * stride + x]);
    const cv::v_uint8x16 r = cv::v_load(tables + 3 * stride + k);
    const cv::v_uint8x16 rmin = cv::v_load(tables + 4 * stride + k);
    const cv::v_uint8x16 rmax = cv::v_load(tables + 5 * stride + k);
    // Saturating u8 subtraction is max(a - b, 0).
    const cv::v_uint8x16 left_to_right = cv::v_max(l - rmax, rmin - l);
    const cv::v_uint8x16 right_to_left = cv::v_max(r - lmax, lmin - r);
    return cv::v_min(left_to_right, right_to_left);
  };
  const std::int16_t invalid = with_gradient ? 2 * kInvalidRawCost : kInvalidRawCost;
  for (int x = 0; x < w; ++x) {
    const int k0 = w - 1 - x;  // right pixel x - d sits at reversed index k0 + d
    std::int16_t* out = ws.raw.data() + std::size_t(x) * lt;
    for (int d = 0; d < lt; d += 2 * kLanes) {
      cv::v_uint16x8 low, high;
      cv::v_expand(dissimilarity(t, x, k0 + d), low, high);
      if (with_gradient) {
        cv::v_uint16x8 gradient_low, gradient_high;
        cv::v_expand(dissimilarity(t + 6 * stride, x, k0 + d), gradient_low, gradient_high);
        low = low + gradient_low;
        high = high + gradient_high;
      }
      cv::v_store(out + d, cv::v_reinterpret_as_s16(low + low));
      if (d + kLanes < lt) cv::v_store(out + d + kLanes, cv::v_reinterpret_as_s16(high + high));
    }
    // Outside the right image (d > x) or beyond the searched range.
    for (int d = std::min(x + 1, lt); d < lt; ++d) out[d] = invalid;
    for (int d = disparities; d < std::min(x + 1, lt); ++d) out[d] = invalid;
  }
}

// Horizontal box sum of raw over [x - radius, x + radius] (replicated ends) into `sum`.
void horizontalSum(RowWorkspace& ws, std::int16_t* sum) {
  const int w = ws.width;
  const int lt = ws.lanes_total;
  const int r = ws.radius;
  const std::int16_t* raw = ws.raw.data();
  auto column = [&](int x) { return raw + std::size_t(std::clamp(x, 0, w - 1)) * lt; };
  for (int d = 0; d < lt; d += kLanes) {
    v_int16x8 acc = cv::v_setzero_s16();
    for (int x = -r; x <= r; ++x) acc = cv::v_add_wrap(acc, cv::v_load(column(x) + d));
    cv::v_store(sum + d, acc);
  }
  for (int x = 1; x < w; ++x) {
    const std::int16_t* add = column(x + r);
    const std::int16_t* remove = column(x - r - 1);
    const std::int16_t* previous = sum + std::size_t(x - 1) * lt;
    std::int16_t* current = sum + std::size_t(x) * lt;
    for (int d = 0; d < lt; d += kLanes) {
      const v_int16x8 value =
          cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(previous + d), cv::v_load(add + d)), cv::v_load(remove + d));
      cv::v_store(current + d, value);
    }
  }
}

void gradientFlags(const std::uint8_t* left, const std::uint8_t* right, RowWorkspace& ws) {
  const int w = ws.width;
  // A left pixel lies left of an intensity gradient when its row varies over [x, x + 2]; a
  // right pixel right of one when its row varies over [r - 2, r] (BT).
  for (int x = 0; x < w; ++x) {
    int low = 255, high = 0;
    for (int i = x; i <= std::min(x + 2, w - 1); ++i) {
      low = std::min(low, int(left[i]));
      high = std::max(high, int(left[i]));
    }
    ws.left_gradient[x] = high - low >= kGradientThreshold;
  }
  std::fill(ws.right_penalty_rev.begin(), ws.right_penalty_rev.end(), kForbidden);
  for (int r = 0; r < w; ++r) {
    int low = 255, high = 0;
    for (int i = std::max(r - 2, 0); i <= r; ++i) {
      low = std::min(low, int(right[i]));
      high = std::max(high, int(right[i]));
    }
    ws.right_penalty_rev[w - 1 - r] = high - low >= kGradientThreshold ? 0 : kForbidden;
  }
}

// Choice codes in `choices`: bits 0-1 how the match state was reached (0 same disparity from
// the previous column, 1 end of a left-occluded gap, 2 after a right occlusion), bit 2 how
// the gap state was reached (0 gap opened after a match, 1 gap extended).
// 3 a slant step from disparity d - 1 (bit 3 clear) or d + 1 (bit 3 set).
constexpr std::int8_t kFromMatch = 0, kFromGap = 1, kFromRightOcclusion = 2, kFromSlant = 3, kGapExtended = 4,
                      kSlantFromHigher = 8;

// The DP over one row's cost (ws.cost) and the traceback into ws.row_disparity.
void matchRow(int disparities, int occlusion_penalty, int match_reward, int slant_penalty, bool fill_occlusions,
              RowWorkspace& ws) {
  const int w = ws.width;
  const int lt = ws.lanes_total;
  const std::int16_t* cost = ws.cost.data();
  std::int16_t* m_store = ws.m_store.data() + kLanes;
  std::int8_t* choices = ws.choices.data();
  const v_int16x8 occlusion = cv::v_setall_s16(std::int16_t(occlusion_penalty));
  const v_int16x8 reward = cv::v_setall_s16(std::int16_t(match_reward));
  const v_int16x8 one = cv::v_setall_s16(1);
  const v_int16x8 two = cv::v_setall_s16(2);
  const v_int16x8 three = cv::v_setall_s16(3);
  const v_int16x8 four = cv::v_setall_s16(4);
  const v_int16x8 eight = cv::v_setall_s16(8);
  const v_int16x8 slant = cv::v_setall_s16(std::int16_t(slant_penalty));
  const v_int16x8 zero = cv::v_setzero_s16();
  const v_int16x8 infinity = cv::v_setall_s16(kInf);
  const std::int16_t* invalid = ws.invalid.data();
  alignas(16) std::int16_t mask[kLanes] = {};
  mask[0] = kInf;
  const v_int16x8 first_lane_mask = cv::v_load(mask);
  mask[0] = 0;
  mask[kLanes - 1] = kInf;
  const v_int16x8 last_lane_mask = cv::v_load(mask);

  // Column 0: only (0, 0) matches; the gap state (0, 0) is the left border (free).
  std::fill(ws.g_prev.begin(), ws.g_prev.end(), kInf);
  for (int d = 0; d < lt; ++d) m_store[d] = kInf;
  m_store[0] = std::int16_t(cost[0] - match_reward);
  std::int16_t* g_prev = ws.g_prev.data() + kLanes;  // g_prev[-1] is a padding cell (kInf)
  std::int16_t* g_cur = ws.g_cur.data() + kLanes;
  g_prev[0] = 0;
  std::fill(choices, choices + lt, std::int8_t(0));
  std::int16_t previous_min = m_store[0];

  for (int x = 1; x < w; ++x) {
    const std::int16_t* m_previous = m_store + std::size_t(x - 1) * lt;
    std::int16_t* m_current = m_store + std::size_t(x) * lt;
    const std::int16_t* cost_x = cost + std::size_t(x) * lt;
    std::int8_t* choice_x = choices + std::size_t(x) * lt;
    // Right occlusion into (x, d) from (x - 1, d') for any d' > d: suffix minima of the previous
    // column plus the gradient rule at right pixel x - d', eight lanes at a time from the top.
    const std::int16_t* penalty = ws.right_penalty_rev.data() + (w - 1 - x);
    // In-vector suffix minima first (independent), then a short scalar chain over the vector
    // minima (lane 0 of each), then the carries applied: no long vector dependency chain.
    ws.suffix[lt] = kInf;
    std::int16_t* block_min = ws.block_min.data();
    for (int d = 0; d < lt; d += kLanes) {
      v_int16x8 v = cv::v_load(m_previous + d) + cv::v_load(penalty + d);
      v = cv::v_min(v, cv::v_rotate_right<1>(v, infinity));
      v = cv::v_min(v, cv::v_rotate_right<2>(v, infinity));
      v = cv::v_min(v, cv::v_rotate_right<4>(v, infinity));
      cv::v_store(ws.suffix.data() + d, v);
      block_min[d / kLanes] = cv::v_extract_n<0>(v);
    }
    std::int16_t carry = kInf;
    for (int b = lt / kLanes - 1; b >= 0; --b) {
      const std::int16_t own = block_min[b];
      block_min[b] = carry;  // minimum over the vectors above b
      carry = std::min(carry, own);
    }
    for (int d = 0; d < lt - kLanes; d += kLanes) {
      cv::v_store(ws.suffix.data() + d,
                  cv::v_min(cv::v_load(ws.suffix.data() + d), cv::v_setall_s16(block_min[d / kLanes])));
    }
    const v_int16x8 gap_end_penalty = cv::v_setall_s16(ws.left_gradient[x - 1] ? 0 : kForbidden);
    // Costs stay near zero (int16 saturation only ever touches hopeless cells): the previous
    // column's minimum is subtracted on the way.
    const v_int16x8 shift = cv::v_setall_s16(previous_min);
    const std::int16_t* invalid_x = invalid + std::size_t(std::min(x, lt)) * lt;
    v_int16x8 minimum = infinity;
    for (int d = 0; d < lt; d += kLanes) {
      const v_int16x8 from_match = cv::v_load(m_previous + d);
      const v_int16x8 gap_previous = cv::v_load(g_prev + d - 1);  // G[x - 1][d - 1]
      const v_int16x8 from_gap = gap_previous + gap_end_penalty;
      const v_int16x8 from_right = cv::v_load(ws.suffix.data() + d + 1) + occlusion;
      v_int16x8 from_lower = cv::v_load(m_previous + d - 1);
      v_int16x8 from_higher = cv::v_load(m_previous + d + 1);
      if (d == 0) from_lower = from_lower + first_lane_mask;             // no disparity -1
      if (d == lt - kLanes) from_higher = from_higher + last_lane_mask;  // nor lanes_total
      const v_int16x8 slant_from_higher = from_higher < from_lower;
      const v_int16x8 from_slant = cv::v_min(from_lower, from_higher) + slant;
      const v_int16x8 use_gap = from_gap < from_match;
      v_int16x8 best = cv::v_min(from_match, from_gap);
      const v_int16x8 use_right = from_right < best;
      best = cv::v_min(best, from_right);
      const v_int16x8 use_slant = from_slant < best;
      best = cv::v_min(best, from_slant);
      const v_int16x8 cell_cost = cv::v_load(cost_x + d) + cv::v_load(invalid_x + d);
      const v_int16x8 match = (best - shift) + (cell_cost - reward);
      cv::v_store(m_current + d, match);
      minimum = cv::v_min(minimum, match);
      // Gap at left pixel x: opened after the match (x - 1, d) or extended from (x - 1, d - 1).
      const v_int16x8 opened = from_match + occlusion;
      const v_int16x8 extend = opened > gap_previous;
      cv::v_store(g_cur + d, cv::v_min(opened, gap_previous) - shift);
      const v_int16x8 code = cv::v_select(use_slant, three | (slant_from_higher & eight),
                                          cv::v_select(use_right, two, cv::v_select(use_gap, one, zero))) |
                             (extend & four);
      cv::v_pack_store(choice_x + d, code);
    }
    // The left border gap (d == x: no right pixel matched yet) needs no intensity gradient.
    if (x < lt && x < disparities) {
      const int border = int(g_prev[x - 1]) - previous_min;
      const int cell_cost = std::min<int>(int(cost_x[x]) + invalid_x[x], kInf);
      const int best_without = int(m_current[x]) - cell_cost + match_reward;
      if (border < best_without) {
        m_current[x] = std::int16_t(std::clamp(border + cell_cost - match_reward, -int(kInf), int(kInf)));
        choice_x[x] = std::int8_t((choice_x[x] & kGapExtended) | kFromGap);
        minimum = cv::v_min(minimum, cv::v_setall_s16(m_current[x]));
      }
    }
    previous_min = cv::v_reduce_min(minimum);
    std::swap(g_prev, g_cur);
  }

  // Traceback from the best match in the last column.
  const std::int16_t* m_last = m_store + std::size_t(w - 1) * lt;
  int d = 0;
  for (int k = 1; k < disparities; ++k) {
    if (m_last[k] < m_last[d]) d = k;
  }
  std::vector<std::int16_t>& out = ws.row_disparity;
  bool in_gap = false;
  for (int x = w - 1; x >= 0; --x) {
    const std::int8_t choice = choices[std::size_t(x) * lt + d];
    if (in_gap) {
      out[x] = -1;
      if (x == 0) break;
      if (choice & kGapExtended) {
        --d;
      } else {
        in_gap = false;
      }
      continue;
    }
    out[x] = std::int16_t(d);
    if (x == 0) break;
    switch (choice & 3) {
      case kFromGap:
        in_gap = true;
        --d;
        break;
      case kFromRightOcclusion: {
        const std::int16_t* m_previous = m_store + std::size_t(x - 1) * lt;
        const std::int16_t* penalty = ws.right_penalty_rev.data() + (w - 1 - x);
        int best = d + 1;
        int best_cost = std::numeric_limits<int>::max();
        for (int k = d + 1; k < lt; ++k) {
          const int candidate = int(m_previous[k]) + penalty[k];
          if (candidate < best_cost) {
            best_cost = candidate;
            best = k;
          }
        }
        d = best;
        break;
      }
      case kFromSlant:
        d += (choice & kSlantFromHigher) ? 1 : -1;
        break;
      default:
        break;
    }
  }
  if (fill_occlusions) {
    // Gap pixels see the background: the smaller disparity of the two matches around them,
    // which is the match on their left; the left border gap takes the first match.
    int last = -1;
    for (int x = 0; x < w; ++x) {
      if (out[x] >= 0) {
        last = out[x];
      } else if (last >= 0) {
        out[x] = std::int16_t(last);
      }
    }
    int first = -1;
    for (int x = 0; x < w && first < 0; ++x) first = out[x];
    for (int x = 0; x < w && out[x] < 0; ++x) out[x] = std::int16_t(first);
  }
}

// BT's post-processing along columns (see the header).
void propagateReliableColumns(const cv::Mat& grey_left, const cv::Mat& input, cv::Mat& output,
                              const BtStereoParameters& parameters) {
  // Vertical intensity variation over 3 pixels (max - min), then everything transposed so
  // that the columns are contiguous rows.
  const cv::Mat kernel = cv::Mat::ones(3, 1, CV_8U);
  cv::Mat high, low;
  cv::dilate(grey_left, high, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::erode(grey_left, low, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::Mat variation_t, input_t;
  cv::transpose(high - low, variation_t);
  cv::transpose(input, input_t);
  cv::Mat output_t = input_t.clone();
  const int h = input_t.cols;  // pixels per column
  cv::parallel_for_(cv::Range(0, input_t.rows), [&](const cv::Range& columns) {
    std::vector<int> run(static_cast<std::size_t>(h));
    for (int x = columns.start; x < columns.end; ++x) {
      const std::uint8_t* variation = variation_t.ptr<std::uint8_t>(x);
      const std::int16_t* in = input_t.ptr<std::int16_t>(x);
      std::int16_t* out = output_t.ptr<std::int16_t>(x);
      for (int start = 0; start < h;) {
        int end = start + 1;
        while (end < h && in[end] == in[start]) ++end;
        for (int y = start; y < end; ++y) run[std::size_t(y)] = in[start] < 0 ? 0 : end - start;
        start = end;
      }
      for (int start = 0; start < h;) {
        const std::int16_t value = in[start];
        const int length = run[std::size_t(start)];
        const int end = start + std::max(length, 1);
        if (value >= 0 && length >= parameters.reliability_threshold) {
          auto protectedPixel = [&](int y) {
            const int own = run[std::size_t(y)];
            return variation[y] >= kGradientThreshold || own >= parameters.reliability_threshold ||
                   (parameters.reliability_buffer_factor > 0 &&
                    own * 100 >= length * parameters.reliability_buffer_factor);
          };
          for (int y = start - 1; y >= 0 && !protectedPixel(y); --y) out[y] = value;
          for (int y = end; y < h && !protectedPixel(y); ++y) out[y] = value;
        }
        start = end;
      }
    }
  });
  cv::transpose(output_t, output);
}

cv::Mat toGrey8(const cv::Mat& image, const char* name) {
  SP_CHECK(!image.empty(), name, " image is empty");
  SP_CHECK(image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3), name,
           " image must be CV_8UC1 or CV_8UC3, got type ", image.type());
  if (image.channels() == 1) return image.isContinuous() ? image : image.clone();
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

// Horizontal derivative as an 8-bit image (128 = flat): the same dissimilarity on it is
// insensitive to brightness offsets between the cameras.
cv::Mat horizontalGradient(const cv::Mat& grey) {
  cv::Mat sobel;
  cv::Sobel(grey, sobel, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Mat result(grey.size(), CV_8U);
  for (int y = 0; y < grey.rows; ++y) {
    const std::int16_t* in = sobel.ptr<std::int16_t>(y);
    std::uint8_t* out = result.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) out[x] = std::uint8_t(128 + 2 * std::clamp<int>(in[x], -63, 63));
  }
  return result;
}

}  // namespace

cv::Mat computeBtDisparity(const cv::Mat& left, const cv::Mat& right, const BtStereoParameters& parameters) {
  const Status status = parameters.validate();
  SP_CHECK(status.isOk(), "BT parameters: ", status.message());
  SP_CHECK(left.size() == right.size(), "left ", left.cols, "x", left.rows, " and right ", right.cols, "x", right.rows,
           " images differ in size");
  const cv::Mat grey_left = toGrey8(left, "left");
  const cv::Mat grey_right = toGrey8(right, "right");
  const int w = grey_left.cols;
  const int h = grey_left.rows;
  const int disparities = parameters.max_disparity + 1;
  const int radius = parameters.cost_window / 2;
  const int area = parameters.cost_window * parameters.cost_window * (parameters.gradient_cost ? 2 : 1);
  cv::Mat gradient_left, gradient_right;
  if (parameters.gradient_cost) {
    gradient_left = horizontalGradient(grey_left);
    gradient_right = horizontalGradient(grey_right);
  }
  // Costs are dissimilarity x 2 summed over the window: scale the penalties alike.
  const int occlusion = 2 * area * parameters.occlusion_penalty;
  const int reward = 2 * area * parameters.match_reward;
  const int slant = 2 * area * parameters.slant_penalty;

  auto gradientRow = [](const cv::Mat& gradient, int row) -> const std::uint8_t* {
    return gradient.empty() ? nullptr : gradient.ptr<std::uint8_t>(row);
  };
  cv::Mat raw_disparity(h, w, CV_16S);
  const int stripes = std::max(1, std::min(h, cv::getNumThreads() * 8));
  cv::parallel_for_(
      cv::Range(0, stripes),
      [&](const cv::Range& range) {
        RowWorkspace ws(w, disparities, radius);
        const int ring_size = 2 * radius + 1;
        for (int stripe = range.start; stripe < range.end; ++stripe) {
          const int y0 = int(std::int64_t(h) * stripe / stripes);
          const int y1 = int(std::int64_t(h) * (stripe + 1) / stripes);
          if (y0 >= y1) continue;
          auto horizontalSumsOf = [&](int virtual_row, std::int16_t* target) {
            const int row = std::clamp(virtual_row, 0, h - 1);
            rawRowCost(grey_left.ptr<std::uint8_t>(row), grey_right.ptr<std::uint8_t>(row),
                       gradientRow(gradient_left, row), gradientRow(gradient_right, row), disparities, ws);
            horizontalSum(ws, target);
          };
          auto slotOf = [&](int virtual_row) -> std::vector<std::int16_t>& {
            return ws.ring[std::size_t((virtual_row % ring_size + ring_size) % ring_size)];
          };
          if (radius == 0) {
            // The classic pixel-to-pixel cost: no aggregation.
            for (int y = y0; y < y1; ++y) {
              rawRowCost(grey_left.ptr<std::uint8_t>(y), grey_right.ptr<std::uint8_t>(y), gradientRow(gradient_left, y),
                         gradientRow(gradient_right, y), disparities, ws);
              ws.cost.swap(ws.raw);
              gradientFlags(grey_left.ptr<std::uint8_t>(y), grey_right.ptr<std::uint8_t>(y), ws);
              matchRow(disparities, occlusion, reward, slant, parameters.fill_occlusions, ws);
              std::copy(ws.row_disparity.begin(), ws.row_disparity.end(), raw_disparity.ptr<std::int16_t>(y));
            }
            continue;
          }
          const std::size_t cells = ws.cost.size();
          std::fill(ws.cost.begin(), ws.cost.end(), std::int16_t(0));
          for (int v = y0 - radius; v <= y0 + radius; ++v) {
            std::vector<std::int16_t>& slot = slotOf(v);
            horizontalSumsOf(v, slot.data());
            for (std::size_t i = 0; i < cells; i += kLanes) {
              cv::v_store(ws.cost.data() + i,
                          cv::v_add_wrap(cv::v_load(ws.cost.data() + i), cv::v_load(slot.data() + i)));
            }
          }
          for (int y = y0; y < y1; ++y) {
            if (y > y0) {
              // Slide the vertical window: row y + radius replaces row y - radius - 1 (same slot).
              std::vector<std::int16_t>& slot = slotOf(y + radius);
              horizontalSumsOf(y + radius, ws.incoming.data());
              for (std::size_t i = 0; i < cells; i += kLanes) {
                const v_int16x8 sum =
                    cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(ws.cost.data() + i), cv::v_load(ws.incoming.data() + i)),
                                   cv::v_load(slot.data() + i));
                cv::v_store(ws.cost.data() + i, sum);
              }
              slot.swap(ws.incoming);
            }
            gradientFlags(grey_left.ptr<std::uint8_t>(y), grey_right.ptr<std::uint8_t>(y), ws);
            matchRow(disparities, occlusion, reward, slant, parameters.fill_occlusions, ws);
            std::copy(ws.row_disparity.begin(), ws.row_disparity.end(), raw_disparity.ptr<std::int16_t>(y));
          }
        }
      },
      stripes);

  cv::Mat propagated;
  propagateReliableColumns(grey_left, raw_disparity, propagated, parameters);
  cv::Mat result(h, w, CV_16U);
  for (int y = 0; y < h; ++y) {
    const std::int16_t* in = propagated.ptr<std::int16_t>(y);
    std::uint16_t* out = result.ptr<std::uint16_t>(y);
    for (int x = 0; x < w; ++x) out[x] = in[x] > 0 ? std::uint16_t(in[x] * 16) : 0;
  }
  if (parameters.median_size > 0) {
    cv::Mat filtered;
    cv::medianBlur(result, filtered, parameters.median_size);
    result = filtered;
  }
  return result;
}

}  // namespace seampilot
