#include "seampilot/core/bt_stereo.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#if !CV_SIMD128
#error "bt_stereo.cpp needs OpenCV's 128-bit universal intrinsics (SSE2 / NEON)"
#endif

// The AVX2 kernels are compiled with a target attribute (no -mavx2 for the whole build; GCC's
// target pragma or clang's attribute pragma) and chosen at run time by __builtin_cpu_supports.
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
#define SEAMPILOT_BT_AVX2 1
#include <immintrin.h>
#else
#define SEAMPILOT_BT_AVX2 0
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
  if (threads < 0 || threads > 256) return Status::error(detail::concat("threads must be in [0, 256], got ", threads));
  if (simd == BtSimd::kAvx2 && !btAvx2Supported()) return Status::error("simd: this CPU has no AVX2");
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

constexpr int kLanes = v_int16x8::nlanes;      // 8, the aggregation loops' width
constexpr int kPad = 16;                       // disparities padded to whole AVX2 vectors (and SSE2 pairs)
constexpr std::int16_t kInf = 30000;           // an impossible cell; saturating adds keep it there
constexpr std::int16_t kForbidden = 20000;     // a discontinuity without an intensity gradient
constexpr int kGradientThreshold = 5;          // BT's minimum variation over 3 pixels (grey levels)
constexpr std::int16_t kInvalidRawCost = 510;  // cost of a cell outside the right image before aggregation

// Everything one thread needs for a row; kept per thread between frames (workspaceFor).
struct RowWorkspace {
  int width = 0;
  int disparities = 0;
  int lanes_total = 0;  // disparities padded to a multiple of kPad
  int radius = 0;
  // Per-row intensity tables (rangeTables), table_stride bytes each, padded for the loads.
  std::vector<std::uint8_t> tables;
  std::size_t table_stride = 0;
  std::vector<std::uint8_t> scratch;            // 3 W bytes for the reversed tables
  std::vector<std::int16_t> raw;                // W x lanes_total
  std::vector<std::vector<std::int16_t>> ring;  // horizontal sums per virtual row
  std::vector<std::int16_t> cost;               // vertical sum of the ring
  std::vector<std::int16_t> m_store;            // DP match costs, W x lanes_total
  std::vector<std::int8_t> choices;             // W x lanes_total
  std::vector<std::int16_t> g_prev, g_cur;      // gap costs (kPad leading padding cells)
  std::vector<std::int16_t> right_penalty_rev;  // 0 or kForbidden, index W-1-r
  std::vector<std::uint8_t> left_gradient;      // per left x
  std::vector<std::int16_t> row_disparity;      // per left x, -1 unknown
  std::vector<std::int16_t> invalid;            // (lanes_total + 1) x lanes_total: kInf where d > x or d >= D
  std::vector<std::int16_t> incoming;           // horizontal sums of the row entering the vertical window

  RowWorkspace(int w, int disparities_in, int r) : width(w), disparities(disparities_in), radius(r) {
    // Disparities padded to whole vectors; the d +- 1 neighbours beyond the first and last
    // lane are masked in matchRowKernel.
    lanes_total = (disparities + kPad - 1) / kPad * kPad;
    const std::size_t cells = std::size_t(w) * lanes_total;
    table_stride = std::size_t(w + lanes_total + 2 * kPad);
    tables.assign(12 * table_stride, 0);
    scratch.resize(3 * std::size_t(w));
    raw.resize(cells);
    ring.assign(r > 0 ? 2 * r + 1 : 0, std::vector<std::int16_t>(cells));
    cost.resize(cells);
    m_store.assign(cells + kPad, kInf);  // leading padding cells
    choices.resize(cells);
    g_prev.assign(lanes_total + kPad, kInf);
    g_cur.assign(lanes_total + kPad, kInf);
    right_penalty_rev.assign(w + lanes_total + kPad, kForbidden);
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

// This thread's workspace, reallocated only when the image width, the disparities or the
// window change: no allocation per frame in a live view.
RowWorkspace& workspaceFor(int w, int disparities, int radius) {
  thread_local std::unique_ptr<RowWorkspace> cached;
  if (!cached || cached->width != w || cached->disparities != disparities || cached->radius != radius) {
    cached = std::make_unique<RowWorkspace>(w, disparities, radius);
  }
  return *cached;
}

// The intensity range of a row's linear interpolant around each pixel: [min, max] of the
// pixel and the half-way values to its neighbours (rounded down), for BT's dissimilarity.
// Reversed tables (index W-1-i) are made forward in `scratch` (3 W bytes) and copied back to
// front, so that both loops vectorise.
void rangeTables(const std::uint8_t* row, int w, std::uint8_t* value, std::uint8_t* low, std::uint8_t* high,
                 bool reversed, std::uint8_t* scratch) {
  std::uint8_t* v = reversed ? scratch : value;
  std::uint8_t* lo = reversed ? scratch + w : low;
  std::uint8_t* hi = reversed ? scratch + 2 * w : high;
  auto at = [&](int i, int minus_neighbour, int plus_neighbour) {
    const int c = row[i];
    const int minus = (c + minus_neighbour) >> 1;
    const int plus = (c + plus_neighbour) >> 1;
    v[i] = std::uint8_t(c);
    lo[i] = std::uint8_t(std::min(c, std::min(minus, plus)));
    hi[i] = std::uint8_t(std::max(c, std::max(minus, plus)));
  };
  at(0, row[0], row[std::min(1, w - 1)]);
  for (int i = 1; i < w - 1; ++i) {
    const int c = row[i];
    const int minus = (c + row[i - 1]) >> 1;
    const int plus = (c + row[i + 1]) >> 1;
    v[i] = std::uint8_t(c);
    lo[i] = std::uint8_t(std::min(c, std::min(minus, plus)));
    hi[i] = std::uint8_t(std::max(c, std::max(minus, plus)));
  }
  if (w > 1) at(w - 1, row[w - 2], row[w - 1]);
  if (reversed) {
    std::reverse_copy(v, v + w, value);
    std::reverse_copy(lo, lo + w, low);
    std::reverse_copy(hi, hi + w, high);
  }
}

// Tables: 0-2 left value/low/high, 3-5 right (reversed: index W-1-r), 6-11 the same for gradients.
void fillRangeTables(const std::uint8_t* left, const std::uint8_t* right, const std::uint8_t* gradient_left,
                     const std::uint8_t* gradient_right, RowWorkspace& ws) {
  const int w = ws.width;
  std::uint8_t* t = ws.tables.data();
  const std::size_t stride = ws.table_stride;
  std::uint8_t* scratch = ws.scratch.data();
  rangeTables(left, w, t, t + stride, t + 2 * stride, false, scratch);
  rangeTables(right, w, t + 3 * stride, t + 4 * stride, t + 5 * stride, true, scratch);
  if (gradient_left != nullptr) {
    rangeTables(gradient_left, w, t + 6 * stride, t + 7 * stride, t + 8 * stride, false, scratch);
    rangeTables(gradient_right, w, t + 9 * stride, t + 10 * stride, t + 11 * stride, true, scratch);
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
  auto varies = [](int a, int b, int c) {
    return std::max(a, std::max(b, c)) - std::min(a, std::min(b, c)) >= kGradientThreshold;
  };
  std::uint8_t* left_gradient = ws.left_gradient.data();
  for (int x = 0; x + 2 < w; ++x) left_gradient[x] = varies(left[x], left[x + 1], left[x + 2]);
  for (int x = std::max(w - 2, 0); x < w; ++x)
    left_gradient[x] = varies(left[x], left[std::min(x + 1, w - 1)], left[x]);
  std::fill(ws.right_penalty_rev.begin(), ws.right_penalty_rev.end(), kForbidden);
  std::int16_t* penalty = ws.right_penalty_rev.data() + (w - 1);  // penalty[-r] for right pixel r
  for (int r = 0; r < std::min(2, w); ++r)
    penalty[-r] = varies(right[0], right[std::max(r - 1, 0)], right[r]) ? 0 : kForbidden;
  for (int r = 2; r < w; ++r) penalty[-r] = varies(right[r - 2], right[r - 1], right[r]) ? 0 : kForbidden;
}

// Choice codes in `choices`: bits 0-1 how the match state was reached (0 same disparity from
// the previous column, 1 end of a left-occluded gap, 2 after a right occlusion, 3 a slant
// step from disparity d - 1 (bit 3 clear) or d + 1 (bit 3 set)), bit 2 how the gap state was
// reached (0 gap opened after a match, 1 gap extended).
constexpr std::int8_t kFromMatch = 0, kFromGap = 1, kFromRightOcclusion = 2, kFromSlant = 3, kGapExtended = 4,
                      kSlantFromHigher = 8;

// ---- the 128-bit baseline: OpenCV's universal intrinsics (SSE2 on x86, NEON on ARM)
namespace simd_baseline {
using VS = cv::v_int16x8;
using VU = cv::v_uint8x16;
constexpr int kN = VS::nlanes;
inline VS loadS(const std::int16_t* p) {
  return cv::v_load(p);
}
inline void storeS(std::int16_t* p, const VS& v) {
  cv::v_store(p, v);
}
inline VS setS(std::int16_t value) {
  return cv::v_setall_s16(value);
}
inline VS addSat(const VS& a, const VS& b) {
  return a + b;
}  // OpenCV's int16 + and - saturate
inline VS subSat(const VS& a, const VS& b) {
  return a - b;
}
inline VS minS(const VS& a, const VS& b) {
  return cv::v_min(a, b);
}
inline VS lessS(const VS& a, const VS& b) {
  return a < b;
}
inline VS greaterS(const VS& a, const VS& b) {
  return a > b;
}
inline VS andS(const VS& a, const VS& b) {
  return a & b;
}
inline VS orS(const VS& a, const VS& b) {
  return a | b;
}
inline VS selectS(const VS& mask, const VS& a, const VS& b) {
  return cv::v_select(mask, a, b);
}
inline void storeCodes(std::int8_t* p, const VS& v) {
  cv::v_pack_store(p, v);
}
inline std::int16_t reduceMin(const VS& v) {
  return cv::v_reduce_min(v);
}
inline VS suffixMin(VS v, const VS& infinity) {
  v = cv::v_min(v, cv::v_rotate_right<1>(v, infinity));
  v = cv::v_min(v, cv::v_rotate_right<2>(v, infinity));
  return cv::v_min(v, cv::v_rotate_right<4>(v, infinity));
}
inline VS shiftDownOne(const VS& v, const VS& fill) {
  return cv::v_rotate_right<1>(v, fill);
}
inline VS broadcastFirstLane(const VS& v) {
  return cv::v_setall_s16(cv::v_extract_n<0>(v));
}
inline VU loadU(const std::uint8_t* p) {
  return cv::v_load(p);
}
inline VU setU(std::uint8_t value) {
  return cv::v_setall_u8(value);
}
inline VU subSatU(const VU& a, const VU& b) {
  return a - b;
}
inline VU maxU(const VU& a, const VU& b) {
  return cv::v_max(a, b);
}
inline VU minU(const VU& a, const VU& b) {
  return cv::v_min(a, b);
}
inline void expandU(const VU& v, VS& low, VS& high) {
  cv::v_uint16x8 l, h;
  cv::v_expand(v, l, h);
  low = cv::v_reinterpret_as_s16(l);
  high = cv::v_reinterpret_as_s16(h);
}
#include "bt_stereo_kernels.inc"
}  // namespace simd_baseline

#if SEAMPILOT_BT_AVX2
// ---- 256-bit AVX2, compiled for that target only and chosen at run time
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2")
#endif
namespace simd_avx2 {
using VS = __m256i;
using VU = __m256i;
constexpr int kN = 16;
inline VS loadS(const std::int16_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}
inline void storeS(std::int16_t* p, VS v) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v);
}
inline VS setS(std::int16_t value) {
  return _mm256_set1_epi16(value);
}
inline VS addSat(VS a, VS b) {
  return _mm256_adds_epi16(a, b);
}
inline VS subSat(VS a, VS b) {
  return _mm256_subs_epi16(a, b);
}
inline VS minS(VS a, VS b) {
  return _mm256_min_epi16(a, b);
}
inline VS lessS(VS a, VS b) {
  return _mm256_cmpgt_epi16(b, a);
}
inline VS greaterS(VS a, VS b) {
  return _mm256_cmpgt_epi16(a, b);
}
inline VS andS(VS a, VS b) {
  return _mm256_and_si256(a, b);
}
inline VS orS(VS a, VS b) {
  return _mm256_or_si256(a, b);
}
inline VS selectS(VS mask, VS a, VS b) {
  return _mm256_blendv_epi8(b, a, mask);
}
inline void storeCodes(std::int8_t* p, VS v) {
  // packs works per 128-bit half: [v0-7, v0-7 | v8-15, v8-15]; gather the two useful quarters.
  const __m256i packed = _mm256_permute4x64_epi64(_mm256_packs_epi16(v, v), 0x08);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm256_castsi256_si128(packed));
}
inline std::int16_t reduceMin(VS v) {
  __m128i m = _mm_min_epi16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  m = _mm_min_epi16(m, _mm_shuffle_epi32(m, 0x4E));
  m = _mm_min_epi16(m, _mm_shuffle_epi32(m, 0xB1));
  m = _mm_min_epi16(m, _mm_srli_epi32(m, 16));
  return std::int16_t(_mm_cvtsi128_si32(m));
}
// Lanes moved k (< 8) places down, the top filled from `infinity`.
template <int k>
inline VS shiftDown(VS v, VS infinity) {
  const __m256i upper = _mm256_permute2x128_si256(v, infinity, 0x21);  // [v high | infinity low]
  return _mm256_alignr_epi8(upper, v, 2 * k);
}
inline VS suffixMin(VS v, VS infinity) {
  v = _mm256_min_epi16(v, shiftDown<1>(v, infinity));
  v = _mm256_min_epi16(v, shiftDown<2>(v, infinity));
  v = _mm256_min_epi16(v, shiftDown<4>(v, infinity));
  return _mm256_min_epi16(v, _mm256_permute2x128_si256(v, infinity, 0x21));
}
inline VS shiftDownOne(VS v, VS fill) {
  return shiftDown<1>(v, fill);
}
inline VS broadcastFirstLane(VS v) {
  return _mm256_broadcastw_epi16(_mm256_castsi256_si128(v));
}
inline VU loadU(const std::uint8_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}
inline VU setU(std::uint8_t value) {
  return _mm256_set1_epi8(char(value));
}
inline VU subSatU(VU a, VU b) {
  return _mm256_subs_epu8(a, b);
}
inline VU maxU(VU a, VU b) {
  return _mm256_max_epu8(a, b);
}
inline VU minU(VU a, VU b) {
  return _mm256_min_epu8(a, b);
}
inline void expandU(VU v, VS& low, VS& high) {
  low = _mm256_cvtepu8_epi16(_mm256_castsi256_si128(v));
  high = _mm256_cvtepu8_epi16(_mm256_extracti128_si256(v, 1));
}
#include "bt_stereo_kernels.inc"
}  // namespace simd_avx2
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif

bool cpuHasAvx2() {
#if SEAMPILOT_BT_AVX2
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

struct Kernels {
  void (*row_cost)(bool, int, RowWorkspace&);
  void (*match_row)(int, int, int, int, RowWorkspace&);
};

Kernels kernelsFor(BtSimd simd) {
#if SEAMPILOT_BT_AVX2
  if (simd != BtSimd::kBaseline && cpuHasAvx2()) return {simd_avx2::rowCostKernel, simd_avx2::matchRowKernel};
#endif
  (void)simd;
  return {simd_baseline::rowCostKernel, simd_baseline::matchRowKernel};
}

// Traceback of the DP (after matchRowKernel) from the best match in the last column into
// ws.row_disparity (-1 = left-occluded, unless filled).
void traceRow(int disparities, bool fill_occlusions, RowWorkspace& ws) {
  const int w = ws.width;
  const int lt = ws.lanes_total;
  const std::int16_t* m_store = ws.m_store.data() + kPad;
  const std::int8_t* choices = ws.choices.data();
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
      case kFromMatch:  // same disparity as the previous column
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

// The whole-image buffers of one call, kept per calling thread so that a live view does not
// allocate (and page-fault) them anew every frame; cv::Mat::create reuses them at the same size.
struct FrameBuffers {
  cv::Mat sobel, gradient_left, gradient_right, raw_disparity;
  cv::Mat high, low, variation, variation_t, input_t, output_t, propagated, unfiltered;
  cv::Mat mirrored_left, mirrored_right, mirrored_gradient_left, mirrored_gradient_right, mirrored_disparity;
};

// Left-right check: left matches (x, d) whose right pixel x - d has no match within 1 px of d
// in the right-reference pass (`mirrored`: row mirrored, disparities as they are) become
// unknown; with `fill` they take the smaller (background) disparity of the nearest kept
// matches on their row, as occlusions do.
void keepConsistentMatches(cv::Mat& left_disparity, const cv::Mat& mirrored, bool fill) {
  const int w = left_disparity.cols;
  for (int y = 0; y < left_disparity.rows; ++y) {
    std::int16_t* out = left_disparity.ptr<std::int16_t>(y);
    const std::int16_t* back = mirrored.ptr<std::int16_t>(y);
    for (int x = 0; x < w; ++x) {
      const int d = out[x];
      if (d < 0) continue;
      const int r = x - d;
      const int back_d = r >= 0 ? back[w - 1 - r] : -1;
      if (back_d < 0 || std::abs(back_d - d) > 1) out[x] = -1;
    }
    if (!fill) continue;
    int previous = -1;  // last kept disparity on the left
    for (int x = 0; x < w;) {
      if (out[x] >= 0) {
        previous = out[x++];
        continue;
      }
      int end = x;
      while (end < w && out[end] < 0) ++end;
      const int next = end < w ? out[end] : -1;
      const int value = previous < 0 ? next : (next < 0 ? previous : std::min(previous, next));
      for (; x < end; ++x) out[x] = std::int16_t(value);
    }
  }
}

// BT's post-processing along columns (see the header).
void propagateReliableColumns(const cv::Mat& grey_left, const cv::Mat& input, cv::Mat& output,
                              const BtStereoParameters& parameters, int threads, FrameBuffers& buffers) {
  // Vertical intensity variation over 3 pixels (max - min), then everything transposed so
  // that the columns are contiguous rows.
  static const cv::Mat kernel = cv::Mat::ones(3, 1, CV_8U);
  cv::dilate(grey_left, buffers.high, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::erode(grey_left, buffers.low, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::subtract(buffers.high, buffers.low, buffers.variation);
  const cv::Mat& variation_t = buffers.variation_t;
  const cv::Mat& input_t = buffers.input_t;
  cv::transpose(buffers.variation, buffers.variation_t);
  cv::transpose(input, buffers.input_t);
  buffers.input_t.copyTo(buffers.output_t);
  cv::Mat& output_t = buffers.output_t;
  const int h = input_t.cols;  // pixels per column
  auto body = [&](const cv::Range& columns) {
    thread_local std::vector<int> run;
    run.resize(static_cast<std::size_t>(h));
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
  };
  if (threads == 1) {
    body(cv::Range(0, input_t.rows));
  } else {
    cv::parallel_for_(cv::Range(0, input_t.rows), body, threads);
  }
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
void horizontalGradient(const cv::Mat& grey, cv::Mat& sobel, cv::Mat& result) {
  cv::Sobel(grey, sobel, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);
  result.create(grey.size(), CV_8U);
  for (int y = 0; y < grey.rows; ++y) {
    const std::int16_t* in = sobel.ptr<std::int16_t>(y);
    std::uint8_t* out = result.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) out[x] = std::uint8_t(128 + 2 * std::clamp<int>(in[x], -63, 63));
  }
}

}  // namespace

bool btAvx2Supported() {
  return cpuHasAvx2();
}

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
  const Kernels kernels = kernelsFor(parameters.simd);
  const int threads = std::max(1, std::min(h, parameters.threads > 0 ? parameters.threads : cv::getNumThreads()));
  thread_local FrameBuffers buffers;
  cv::Mat gradient_left, gradient_right;  // empty without the gradient term
  if (parameters.gradient_cost) {
    horizontalGradient(grey_left, buffers.sobel, buffers.gradient_left);
    horizontalGradient(grey_right, buffers.sobel, buffers.gradient_right);
    gradient_left = buffers.gradient_left;
    gradient_right = buffers.gradient_right;
  }
  // Costs are dissimilarity x 2 summed over the window: scale the penalties alike.
  const int occlusion = 2 * area * parameters.occlusion_penalty;
  const int reward = 2 * area * parameters.match_reward;
  const int slant = 2 * area * parameters.slant_penalty;

  auto gradientRow = [](const cv::Mat& gradient, int row) -> const std::uint8_t* {
    return gradient.empty() ? nullptr : gradient.ptr<std::uint8_t>(row);
  };
  // The pass being run: left image as reference, or (left-right check) the mirrored pair with
  // the right image as reference.
  const cv::Mat* pass_left = &grey_left;
  const cv::Mat* pass_right = &grey_right;
  const cv::Mat* pass_gradient_left = &gradient_left;
  const cv::Mat* pass_gradient_right = &gradient_right;
  cv::Mat* pass_out = &buffers.raw_disparity;
  bool pass_fill = parameters.fill_occlusions && !parameters.left_right_check;
  // One band of consecutive rows per thread (the vertical window slides within a band).
  auto band = [&](const cv::Range& range) {
    RowWorkspace& ws = workspaceFor(w, disparities, radius);
    const int ring_size = 2 * radius + 1;
    for (int stripe = range.start; stripe < range.end; ++stripe) {
      const int y0 = int(std::int64_t(h) * stripe / threads);
      const int y1 = int(std::int64_t(h) * (stripe + 1) / threads);
      if (y0 >= y1) continue;
      auto rowCost = [&](int row) {
        fillRangeTables(pass_left->ptr<std::uint8_t>(row), pass_right->ptr<std::uint8_t>(row),
                        gradientRow(*pass_gradient_left, row), gradientRow(*pass_gradient_right, row), ws);
        kernels.row_cost(parameters.gradient_cost, disparities, ws);
      };
      auto matchAndStore = [&](int y) {
        gradientFlags(pass_left->ptr<std::uint8_t>(y), pass_right->ptr<std::uint8_t>(y), ws);
        kernels.match_row(disparities, occlusion, reward, slant, ws);
        traceRow(disparities, pass_fill, ws);
        std::copy(ws.row_disparity.begin(), ws.row_disparity.end(), pass_out->ptr<std::int16_t>(y));
      };
      if (radius == 0) {
        // The classic pixel-to-pixel cost: no aggregation.
        for (int y = y0; y < y1; ++y) {
          rowCost(y);
          ws.cost.swap(ws.raw);
          matchAndStore(y);
        }
        continue;
      }
      auto slotOf = [&](int virtual_row) -> std::vector<std::int16_t>& {
        return ws.ring[std::size_t((virtual_row % ring_size + ring_size) % ring_size)];
      };
      auto horizontalSumsOf = [&](int virtual_row, std::int16_t* target) {
        rowCost(std::clamp(virtual_row, 0, h - 1));
        horizontalSum(ws, target);
      };
      const std::size_t cells = ws.cost.size();
      std::fill(ws.cost.begin(), ws.cost.end(), std::int16_t(0));
      for (int v = y0 - radius; v <= y0 + radius; ++v) {
        std::vector<std::int16_t>& slot = slotOf(v);
        horizontalSumsOf(v, slot.data());
        for (std::size_t i = 0; i < cells; i += kLanes) {
          cv::v_store(ws.cost.data() + i, cv::v_add_wrap(cv::v_load(ws.cost.data() + i), cv::v_load(slot.data() + i)));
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
        matchAndStore(y);
      }
    }
  };
  auto runPass = [&] {
    pass_out->create(h, w, CV_16S);
    if (threads == 1) {
      band(cv::Range(0, 1));
    } else {
      cv::parallel_for_(cv::Range(0, threads), band, threads);
    }
  };
  runPass();
  if (parameters.left_right_check) {
    // The same DP with the right image as reference: mirrored, the right image becomes a
    // left one. A left match (x, d) is kept when the right pixel x - d matched back to
    // within 1 px of d (BT's matching is one-to-one along a row only within one pass).
    cv::flip(grey_right, buffers.mirrored_left, 1);
    cv::flip(grey_left, buffers.mirrored_right, 1);
    cv::Mat mirrored_gradient_left, mirrored_gradient_right;
    if (parameters.gradient_cost) {
      horizontalGradient(buffers.mirrored_left, buffers.sobel, buffers.mirrored_gradient_left);
      horizontalGradient(buffers.mirrored_right, buffers.sobel, buffers.mirrored_gradient_right);
      mirrored_gradient_left = buffers.mirrored_gradient_left;
      mirrored_gradient_right = buffers.mirrored_gradient_right;
    }
    pass_left = &buffers.mirrored_left;
    pass_right = &buffers.mirrored_right;
    pass_gradient_left = &mirrored_gradient_left;
    pass_gradient_right = &mirrored_gradient_right;
    pass_out = &buffers.mirrored_disparity;
    runPass();
    keepConsistentMatches(buffers.raw_disparity, buffers.mirrored_disparity, parameters.fill_occlusions);
  }
  const cv::Mat& raw_disparity = buffers.raw_disparity;

  propagateReliableColumns(grey_left, raw_disparity, buffers.propagated, parameters, threads, buffers);
  // The returned image is the only allocation per frame.
  cv::Mat result(h, w, CV_16U);
  cv::Mat& scaled = parameters.median_size > 0 ? buffers.unfiltered : result;
  scaled.create(h, w, CV_16U);
  for (int y = 0; y < h; ++y) {
    const std::int16_t* in = buffers.propagated.ptr<std::int16_t>(y);
    std::uint16_t* out = scaled.ptr<std::uint16_t>(y);
    for (int x = 0; x < w; ++x) out[x] = in[x] > 0 ? std::uint16_t(in[x] * 16) : 0;
  }
  if (parameters.median_size > 0) cv::medianBlur(scaled, result, parameters.median_size);
  return result;
}

}  // namespace seampilot
