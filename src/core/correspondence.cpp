#include "seampilot/core/correspondence.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <span>

#include "rounding.h"
#include "seampilot/core/seams.h"
#include "sparse_rows.h"

namespace seampilot {

const char* viewRoleName(ViewRole role) {
  return role == ViewRole::kLeft ? "left" : "right";
}

std::vector<ViewRole> candidateRoles(const MatchGeometry& geometry, std::optional<ViewRole> asked) {
  if (asked) return {*asked};
  if (geometry.sharedImage()) return {ViewRole::kLeft, ViewRole::kRight};
  return {ViewRole::kLeft};
}

size_t SeamCorrespondence::pointCount() const {
  size_t count = 0;
  for (const auto& polyline : polylines) count += polyline.size();
  return count;
}

// ---- PSVS ----

PsvsMatchGeometry::PsvsMatchGeometry(const PsvsParameters& parameters, DepthRange range)
    : model_(parameters), range_(range) {
  SP_CHECK(range.min_mm > 0 && range.max_mm > range.min_mm, "depth range must satisfy 0 < min < max");
}

PsvsPixelPair PsvsMatchGeometry::pair(ViewRole role, const cv::Point2d& reference, const cv::Point2d& other) const {
  const Eigen::Vector2d ref(reference.x, reference.y), oth(other.x, other.y);
  return role == ViewRole::kLeft ? PsvsPixelPair{ref, oth} : PsvsPixelPair{oth, ref};
}

namespace {
// The point at depth z (OpenCV frame) on the ray of a virtual camera through a pixel.
Eigen::Vector3d pointOnRay(const Eigen::Vector3d& centre, double a_u, double a_v, double u0, double v0,
                           const cv::Point2d& pixel, double z) {
  const double depth = z - centre.z();
  return {centre.x() + (pixel.x - u0) / a_u * depth, centre.y() + (pixel.y - v0) / a_v * depth, z};
}
}  // namespace

std::pair<double, double> PsvsMatchGeometry::offsetRange(ViewRole role, const cv::Point2d& reference) const {
  const auto& p = model_.parameters();
  const bool ref_left = role == ViewRole::kLeft;
  const Eigen::Vector3d centre = ref_left ? model_.leftCentre() : model_.rightCentre();
  const double u0 = ref_left ? p.u_l0 : p.u_r0;
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (double z : {range_.min_mm, range_.max_mm}) {
    const auto pixels = model_.project(pointOnRay(centre, p.a_u, p.a_v, u0, p.v_0, reference, z));
    if (!pixels) continue;
    const double other_u = ref_left ? pixels->right.x() : pixels->left.x();
    low = std::min(low, other_u - reference.x);
    high = std::max(high, other_u - reference.x);
  }
  return {low, high};
}

double PsvsMatchGeometry::otherRow(ViewRole role, const cv::Point2d& reference, double other_u) const {
  const auto& p = model_.parameters();
  if (p.l == 0.0) return reference.y;
  // Triangulate with the rows taken equal, then see where the other view images the point.
  const auto point = model_.triangulate(pair(role, reference, {other_u, reference.y}));
  if (!point) return reference.y;
  const auto pixels = model_.project(*point);
  if (!pixels) return reference.y;
  return role == ViewRole::kLeft ? pixels->right.y() : pixels->left.y();
}

Result<TriangulatedMatch> PsvsMatchGeometry::triangulate(ViewRole role, const cv::Point2d& reference,
                                                         const cv::Point2d& other) const {
  const PsvsPixelPair pixels = pair(role, reference, other);
  auto point = model_.triangulate(pixels);
  if (!point) return point.status();
  TriangulatedMatch match{*point, 0.0};
  if (const auto back = model_.project(*point)) {
    match.reprojection_px =
        std::sqrt(((back->left - pixels.left).squaredNorm() + (back->right - pixels.right).squaredNorm()) / 4);
  }
  return match;
}

double PsvsMatchGeometry::depthSigma(ViewRole role, const cv::Point2d& reference, const cv::Point2d& other,
                                     double sigma_disparity_px) const {
  return model_.depthSigma(pair(role, reference, other), sigma_disparity_px);
}

// ---- Rectified stereo ----

RectifiedStereoGeometry::RectifiedStereoGeometry(const StereoRectification& rectification, DepthRange range)
    : range_(range) {
  SP_CHECK(rectification.P1.rows == 3 && rectification.P1.cols == 4 && rectification.P2.rows == 3 &&
               rectification.P2.cols == 4 && rectification.R1.rows == 3 && rectification.R1.cols == 3,
           "rectification needs P1, P2 (3x4) and R1 (3x3)");
  SP_CHECK(range.min_mm > 0 && range.max_mm > range.min_mm, "depth range must satisfy 0 < min < max");
  cv::Mat p1, p2, r1;
  rectification.P1.convertTo(p1, CV_64F);
  rectification.P2.convertTo(p2, CV_64F);
  rectification.R1.convertTo(r1, CV_64F);
  focal_ = p1.at<double>(0, 0);
  cx_left_ = p1.at<double>(0, 2);
  cx_right_ = p2.at<double>(0, 2);
  cy_ = p1.at<double>(1, 2);
  SP_CHECK(focal_ > 0 && std::abs(p2.at<double>(1, 3)) < 1e-9 * std::max(1.0, std::abs(p2.at<double>(0, 3))),
           "rectification must be horizontal (P2 with a baseline along x only)");
  baseline_ = -p2.at<double>(0, 3) / focal_;  // P2(0,3) = -f * B for the left camera at the origin
  SP_CHECK(baseline_ > 0, "P2's baseline must put the right camera to the right of the left one");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) left_from_rectified_(r, c) = r1.at<double>(c, r);
}

std::pair<double, double> RectifiedStereoGeometry::offsetRange(ViewRole role, const cv::Point2d&) const {
  // u_right - u_left = (cx_right - cx_left) - f B / Z.
  const double near = (cx_right_ - cx_left_) - focal_ * baseline_ / range_.min_mm;
  const double far = (cx_right_ - cx_left_) - focal_ * baseline_ / range_.max_mm;
  if (role == ViewRole::kLeft) return {near, far};
  return {-far, -near};
}

Result<TriangulatedMatch> RectifiedStereoGeometry::triangulate(ViewRole role, const cv::Point2d& reference,
                                                               const cv::Point2d& other) const {
  const cv::Point2d left = role == ViewRole::kLeft ? reference : other;
  const cv::Point2d right = role == ViewRole::kLeft ? other : reference;
  const double disparity = (left.x - cx_left_) - (right.x - cx_right_);
  if (!(disparity > 0)) {
    return Status::error(
        detail::concat("disparity ", disparity, " px is not positive: point at infinity or behind the rig"));
  }
  const double z = focal_ * baseline_ / disparity;
  const double y_mean = 0.5 * (left.y + right.y);
  const Eigen::Vector3d rectified((left.x - cx_left_) * z / focal_, (y_mean - cy_) * z / focal_, z);
  TriangulatedMatch match{left_from_rectified_ * rectified, 0.0};
  // Reprojection: the rows differ by (left.y - right.y); columns are exact by construction.
  match.reprojection_px = std::abs(left.y - right.y) / 2;
  return match;
}

double RectifiedStereoGeometry::depthSigma(ViewRole role, const cv::Point2d& reference, const cv::Point2d& other,
                                           double sigma_disparity_px) const {
  const cv::Point2d left = role == ViewRole::kLeft ? reference : other;
  const cv::Point2d right = role == ViewRole::kLeft ? other : reference;
  const double disparity = (left.x - cx_left_) - (right.x - cx_right_);
  const double z = focal_ * baseline_ / disparity;
  return z * z * sigma_disparity_px / (focal_ * baseline_);
}

// ---- The algorithm ----

namespace {

// A crossing belongs to the candidate's copy when its offset is within this of the offset
// propagated to it.
constexpr double kMaxCrossingInconsistencyPx = 4.0;
constexpr double kMaxStepShiftPx = 1.5;  // a step's row crossing from its edge pixel, across the seam
// The propagation's allowance for an offset carried unobserved along a row (px per px
// along the row, at most kMaxUnobservedOffsetPx): the disparity gradient b tan(tilt) / Z
// of a plate tilted 25 deg at 400 mm is 0.09, twice that with a margin.
constexpr float kUnobservedOffsetGradient = 0.2F;
constexpr float kMaxUnobservedOffsetPx = 20.0F;
constexpr size_t kMaxGapRows = 10;  // the propagation is seeded again across the other copy's gaps
// Samples along the seam without a measurement after which the recent offsets are stale.
constexpr size_t kStaleOffsetSamples = 10;
constexpr double kPsvsMinShallowAngleDeg = 12.0;
// A step sample whose band contrast (bandLevel far minus near, 4-10 px out) is below this share of the
// seam's median is off the seam.
constexpr int kBandNearPx = 4;
constexpr int kBandFarPx = 10;
constexpr double kMinBandShare = 0.5;
// Two cameras: each band's mean within this share of the seam's step of that side's median.
constexpr double kMaxSideLevelShare = 0.5;
constexpr double kMaxOffsetJumpPx = 1.0;  // between neighbouring output points (dropOffsetSpikes)
// The track of the other view's pixels along a polyline (chooseTrack): consecutive choices
// differ in offset by at most kMaxTrackJumpPx plus kUnobservedOffsetGradient per sample
// between them (a seam is continuous in 3D, so its offset is along the seam); each px of
// difference costs kTrackOffsetWeight, a steep sample left without a match kTrackSkipCost
// (the consistency limit: a consistent match is never dearer than none by itself), and a
// choice looks back over at most kTrackLookback samples that have candidates.
constexpr double kMaxTrackJumpPx = 4.0;
constexpr double kTrackOffsetWeight = 0.25;
constexpr double kTrackSkipCost = 4.0;
constexpr size_t kTrackLookback = 40;

// Sorted columns per row, all rows in one array (rows by their start offsets).
struct RowColumns {
  int first_row = 0;
  std::vector<int> starts{0};  // row r holds values[starts[r] .. starts[r + 1])
  std::vector<int> values;

  int rowCount() const { return static_cast<int>(starts.size()) - 1; }
  // Empty outside the indexed rows.
  std::span<const int> row(int y) const {
    const int index = y - first_row;
    if (index < 0 || index >= rowCount()) return {};
    const auto begin = static_cast<size_t>(starts[static_cast<size_t>(index)]);
    const auto end = static_cast<size_t>(starts[static_cast<size_t>(index) + 1]);
    return {values.data() + begin, end - begin};
  }
};

// Edge columns per row inside a window, minus the excluded pixels.
RowColumns indexEdges(const cv::Mat& edges, int row_begin, int row_end, int col_begin, int col_end,
                      const RowColumns* exclude) {
  RowColumns index;
  row_begin = std::max(row_begin, 0);
  row_end = std::min(row_end, edges.rows - 1);
  col_begin = std::max(col_begin, 0);
  col_end = std::min(col_end, edges.cols - 1);
  index.first_row = row_begin;
  index.starts.reserve(static_cast<size_t>(std::max(0, row_end - row_begin + 1)) + 1);
  for (int y = row_begin; y <= row_end; ++y) {
    const uchar* row = edges.ptr<uchar>(y);
    const std::span<const int> excluded = exclude ? exclude->row(y) : std::span<const int>();
    for (int x = detail::nextSetByte(row, col_begin, col_end + 1); x <= col_end;
         x = detail::nextSetByte(row, x + 1, col_end + 1)) {
      if (!std::binary_search(excluded.begin(), excluded.end(), x)) index.values.push_back(x);
    }
    index.starts.push_back(static_cast<int>(index.values.size()));
  }
  return index;
}

RowColumns indexPixels(const std::vector<cv::Point>& pixels) {
  RowColumns index;
  int low = std::numeric_limits<int>::max(), high = std::numeric_limits<int>::min();
  for (const auto& p : pixels) {
    low = std::min(low, p.y);
    high = std::max(high, p.y);
  }
  index.first_row = low;
  // Counting sort by row, then each row sorted and made unique.
  std::vector<int> counts(static_cast<size_t>(high - low + 2), 0);
  for (const auto& p : pixels) ++counts[static_cast<size_t>(p.y - low) + 1];
  std::partial_sum(counts.begin(), counts.end(), counts.begin());
  std::vector<int> values(pixels.size());
  std::vector<int> fill(counts.begin(), counts.end() - 1);
  for (const auto& p : pixels) values[static_cast<size_t>(fill[static_cast<size_t>(p.y - low)]++)] = p.x;
  index.starts.assign(1, 0);
  index.values.reserve(values.size());
  for (size_t r = 0; r + 1 < counts.size(); ++r) {
    const auto begin = values.begin() + counts[r], end = values.begin() + counts[r + 1];
    std::sort(begin, end);
    index.values.insert(index.values.end(), begin, std::unique(begin, end));
    index.starts.push_back(static_cast<int>(index.values.size()));
  }
  return index;
}

// Column of `row` nearest to `x` (row must not be empty).
int nearestColumn(std::span<const int> row, double x) {
  auto it = std::lower_bound(row.begin(), row.end(), static_cast<int>(std::floor(x)));
  if (it == row.end()) return row.back();
  if (it == row.begin()) return *it;
  const int after = *it, before = *(it - 1);
  return (x - before <= after - x) ? before : after;
}

cv::Point2d tangentAt(const std::vector<cv::Point>& pixels, size_t i, bool closed) {
  constexpr long kReach = 3;
  const long n = static_cast<long>(pixels.size());
  if (n < 2) return {1, 0};
  long a = static_cast<long>(i) - kReach, b = static_cast<long>(i) + kReach;
  if (closed) {
    a = ((a % n) + n) % n;
    b = b % n;
  } else {
    a = std::max(a, 0L);
    b = std::min(b, n - 1);
  }
  const cv::Point2d d = cv::Point2d(pixels[static_cast<size_t>(b)]) - cv::Point2d(pixels[static_cast<size_t>(a)]);
  const double norm = std::hypot(d.x, d.y);
  return norm > 0 ? d / norm : cv::Point2d(1, 0);
}

// A zeroed byte grid reused across calls on one thread: the cells set are cleared one by
// one when it goes out of scope (the propagation window can span the image's width while
// the edges in it are a few thousand pixels, so clearing it whole would dominate).
class ScratchGrid {
 public:
  explicit ScratchGrid(size_t size) {
    Storage& storage = threadStorage();
    SP_CHECK(!storage.in_use, "one scratch grid per thread at a time");
    storage.in_use = true;
    shared_ = &storage;
    if (storage.cells.size() < size) storage.cells.resize(size, 0);
    cells_ = storage.cells.data();
  }
  ~ScratchGrid() {
    for (size_t index : set_) cells_[index] = 0;
    shared_->in_use = false;
  }
  ScratchGrid(const ScratchGrid&) = delete;
  ScratchGrid& operator=(const ScratchGrid&) = delete;

  uchar operator[](size_t index) const { return cells_[index]; }
  // Sets a cell to a non-zero value: a cell first set here is cleared later.
  void set(size_t index, uchar value) {
    if (cells_[index] == 0) set_.push_back(index);
    cells_[index] = value;
  }
  // Changes a cell that set() made non-zero (nothing more to clear).
  void change(size_t index, uchar value) { cells_[index] = value; }
  void reserve(size_t cells) { set_.reserve(cells); }

 private:
  struct Storage {
    std::vector<uchar> cells;
    bool in_use = false;
  };
  static Storage& threadStorage() {
    thread_local Storage storage;
    return storage;
  }
  Storage* shared_ = nullptr;
  uchar* cells_ = nullptr;
  std::vector<size_t> set_;
};

struct PropagatedPixel {
  int x;
  double offset;
};

// A steep sample's candidate match: a propagated pixel on its row whose offset is consistent
// with the offset propagated to it.
struct TrackOption {
  size_t sample;       // along the polyline
  int x;               // the other view's pixel
  double offset;       // x minus the reference crossing
  double consistency;  // |offset - the offset propagated to the pixel|
};

// At most one option a sample, `options` ordered by sample: the chain of least cost
// (Viterbi), each option's consistency plus kTrackOffsetWeight per px of offset from the
// chain's previous option, kTrackSkipCost per sample with options left out, and no step
// beyond kMaxTrackJumpPx + kUnobservedOffsetGradient per sample between two choices. A
// greedy choice, nearest the last measurements, stayed on whatever it took first: the
// plate's outline, taken at a polyline's start where both crossed the row, 120 mm off along
// a whole side (the unseen sweep's stereo step polyline of texture 22), or another edge
// 19 px away where the copy's edge ended. Returns, for each option, whether it is chosen.
std::vector<unsigned char> chooseTrack(const std::vector<TrackOption>& options) {
  const size_t count = options.size();
  std::vector<unsigned char> chosen(count, 0);
  if (count == 0) return chosen;
  // The chain's cost is kTrackSkipCost per sample with options minus its gain: each choice
  // gains kTrackSkipCost minus its consistency, less the offset step from its predecessor.
  // Gains add up along a chain, so the best predecessor is found going back only while an
  // earlier sample's best gain so far (prefix_best) could still beat it.
  struct Scratch {
    std::vector<size_t> entry_begin;  // entry e's options: entry_begin[e] .. entry_begin[e + 1]
    std::vector<double> gain, prefix_best;
    std::vector<std::ptrdiff_t> previous;
  };
  thread_local Scratch scratch;
  auto& entry_begin = scratch.entry_begin;
  auto& gain = scratch.gain;
  auto& prefix_best = scratch.prefix_best;
  auto& previous = scratch.previous;
  entry_begin.assign(1, 0);
  for (size_t o = 1; o < count; ++o) {
    if (options[o].sample != options[o - 1].sample) entry_begin.push_back(o);
  }
  const size_t entries = entry_begin.size();
  entry_begin.push_back(count);
  gain.assign(count, 0.0);
  previous.assign(count, -1);
  prefix_best.assign(entries, 0.0);
  double best_gain = 0.0;  // nothing chosen
  std::ptrdiff_t last = -1;
  for (size_t e = 0; e < entries; ++e) {
    for (size_t b = entry_begin[e]; b < entry_begin[e + 1]; ++b) {
      double best = 0.0;  // the chain starts here
      std::ptrdiff_t from = -1;
      for (size_t back = 1; back <= std::min(e, kTrackLookback); ++back) {
        const size_t e_from = e - back;
        if (prefix_best[e_from] <= best) break;
        const auto gap = static_cast<double>(options[b].sample - options[entry_begin[e_from]].sample);
        const double allowance = kMaxTrackJumpPx + kUnobservedOffsetGradient * gap;
        for (size_t a = entry_begin[e_from]; a < entry_begin[e_from + 1]; ++a) {
          const double jump = std::abs(options[b].offset - options[a].offset);
          if (jump > allowance) continue;
          const double total = gain[a] - kTrackOffsetWeight * jump;
          if (total > best) {
            best = total;
            from = static_cast<std::ptrdiff_t>(a);
          }
        }
      }
      gain[b] = kTrackSkipCost - options[b].consistency + best;
      previous[b] = from;
      if (gain[b] > best_gain) {
        best_gain = gain[b];
        last = static_cast<std::ptrdiff_t>(b);
      }
    }
    prefix_best[e] = best_gain;  // the best gain of any option up to this sample
  }
  for (std::ptrdiff_t o = last; o >= 0; o = previous[static_cast<size_t>(o)]) chosen[static_cast<size_t>(o)] = 1;
  return chosen;
}

struct LocalFit {
  double offset = 0;
  double sigma = 0;
  double rms = 0;
  bool ok = false;
};

// Inverse of a symmetric 3x3 matrix by its adjugate; false when (nearly) singular.
bool invertSymmetric3(const double m[6], double inverse[6]) {
  // m = {m00, m01, m02, m11, m12, m22}
  const double c00 = m[3] * m[5] - m[4] * m[4];
  const double c01 = m[2] * m[4] - m[1] * m[5];
  const double c02 = m[1] * m[4] - m[2] * m[3];
  const double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
  const double scale = std::abs(m[0]) * std::abs(m[3]) * std::abs(m[5]);
  if (!(std::abs(det) > 1e-12 * scale) || !std::isfinite(det)) return false;
  const double f = 1.0 / det;
  inverse[0] = c00 * f;
  inverse[1] = c01 * f;
  inverse[2] = c02 * f;
  inverse[3] = (m[0] * m[5] - m[2] * m[2]) * f;
  inverse[4] = (m[1] * m[2] - m[0] * m[4]) * f;
  inverse[5] = (m[0] * m[3] - m[1] * m[1]) * f;
  return true;
}

// Offset at (u, v) from measured neighbours: affine in (u, v) when they spread in 2D,
// affine along their main direction otherwise; up to three rounds of outlier rejection.
// Closed-form 2x2 and 3x3 algebra and no allocation: it runs once per seam pixel.
struct FitScratch {
  std::vector<unsigned char> inlier;
  std::vector<double> x1, x2;  // design columns
  std::vector<double> work;    // for medians
  std::vector<double> residuals;
};

// Median of `values` (reordered), 0 when empty.
double medianOf(std::vector<double>& values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<long>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Whether medianOf(values) would be >= threshold, by counting (no reordering): the median
// is the element at index size / 2 of the sorted values.
bool medianAtLeast(const std::vector<double>& values, double threshold) {
  const auto below = std::count_if(values.begin(), values.end(), [&](double v) { return v < threshold; });
  return static_cast<size_t>(below) <= values.size() / 2;
}

// The local fit's longer windows (correspondSeam step 5): half-widths of the confidence
// intervals in standard errors of the fitted offset, and the neighbours on each side whose
// window levels are taken the median of. The texture's error is correlated along the seam,
// which the standard error does not know: with 2 the weld scene's straight seam keeps most
// of its error (0.29 mm RMS), with 3 a seam around a 100 mm pipe doubles its offset error
// (0.06 -> 0.12 px); 2.5 is between (tests: LongerFitWindows..., docs/seam-to-path.md).
constexpr double kIntervalSigmas = 2.5;
constexpr long kLevelMedianHalfSpan = 8;
// An unmatched steep sample takes the position between its matched neighbours (at most
// this many samples away on each side) when its crossing lies farther than
// kMaxUnmatchedShiftPx across the seam from it and its edge pixel within
// kMaxUnmatchedPixelShiftPx. The texture moves matched crossings by up to 0.45 px; the line
// between the neighbours cuts a polyline's corner by up to 0.7 px (measured: PSVS dark
// polyline, 0.55 and 0.68 px at its two corners, against 0.95 px at the weld zig-zag's row 297).
constexpr long kMaxUnmatchedNeighbourSteps = 3;
constexpr double kMaxUnmatchedShiftPx = 0.8;
constexpr double kMaxUnmatchedPixelShiftPx = 1.0;

// Gates at 3 robust standard deviations: 3 x 1.4826 x the median absolute deviation.
constexpr double kMadGateFactor = 3.0 * 1.4826;
// The gates' floors: offsets within 2 px of the median (the offset's own trend over the
// window) and residuals within 0.4 px are always kept.
constexpr double kMinOffsetGatePx = 2.0;
constexpr double kMinResidualGatePx = 0.4;
// A window reaching far from the point fitted at (across a gap to a line's matched end)
// spans more of the offset's trend: its floor grows by 0.05 px per px of that reach (a plate
// tilted 25 deg at 400 mm with b = 80 mm has 0.09; at 0.1 a wrong far measurement got in).
constexpr double kMaxOffsetGradient = 0.05;
constexpr double kMaxAcrossAxisPx = 4.0;  // a one-sided fit along a line, extrapolated across it
double offsetGateFloor(double reach) {
  return std::max(kMinOffsetGatePx, kMaxOffsetGradient * reach);
}

// The shape of a window's positions from their scatter (covariance) matrix: planar when
// they spread across their main direction (the affine fit in u and v is then determined),
// else the main direction, the larger eigenvalue's eigenvector.
struct ScatterShape {
  bool planar = false;
  double axis_x = 1, axis_y = 0;
};
// `norm(a, b)` is sqrt(a^2 + b^2): std::hypot for the fits that existed first (their
// results stay as they were), a plain square root for the longer windows' fits, which run
// three times a seam point (std::hypot costs several times more).
template <typename Norm>
ScatterShape scatterShapeBy(size_t n, double sxx, double sxy, double syy, Norm norm) {
  // Eigenvalues of the scatter; the main axis is the larger one's eigenvector.
  const double half_trace = 0.5 * (sxx + syy);
  const double root = norm(0.5 * (sxx - syy), sxy);
  const double smallest = half_trace - root, largest = half_trace + root;
  ScatterShape shape;
  shape.planar = n >= 4 && smallest > 0.5;  // px^2 across the main direction
  if (std::abs(sxy) > 1e-12) {
    shape.axis_x = largest - syy;
    shape.axis_y = sxy;
    const double length = norm(shape.axis_x, shape.axis_y);
    shape.axis_x /= length;
    shape.axis_y /= length;
  } else if (syy > sxx) {
    shape.axis_x = 0;
    shape.axis_y = 1;
  }
  return shape;
}
ScatterShape scatterShape(size_t n, double sxx, double sxy, double syy) {
  return scatterShapeBy(n, sxx, sxy, syy, [](double a, double b) { return std::hypot(a, b); });
}
ScatterShape scatterShapeFast(size_t n, double sxx, double sxy, double syy) {
  return scatterShapeBy(n, sxx, sxy, syy, [](double a, double b) { return std::sqrt(a * a + b * b); });
}

// The shape, mean and count of the points `for_each` visits (it calls its argument with each
// cv::Point2d), in two passes: the mean, then the moments about it.
struct PointScatter {
  ScatterShape shape;
  cv::Point2d mean{0, 0};
  size_t count = 0;
};
template <typename ForEach>
PointScatter scatterOf(const ForEach& for_each) {
  PointScatter scatter;
  for_each([&](const cv::Point2d& p) {
    scatter.mean += p;
    ++scatter.count;
  });
  if (scatter.count == 0) return scatter;
  const auto n = static_cast<double>(scatter.count);
  scatter.mean /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for_each([&](const cv::Point2d& p) {
    const double dx = p.x - scatter.mean.x, dy = p.y - scatter.mean.y;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  });
  scatter.shape = scatterShape(scatter.count, sxx / n, sxy / n, syy / n);
  return scatter;
}

// A window's sums with positions relative to the point fitted at.
struct RelativeSums {
  double n, u, v, uu, uv, vv, o, uo, vo;
};

// The affine fit's normal equations from the sums (in u and v when planar, along the main
// axis otherwise), solved: their inverse, the coefficients and the right-hand side; false
// when singular.
bool solveAffine(const ScatterShape& shape, const RelativeSums& sum, double inverse[6], double beta[3], double rhs[3]) {
  double normal[6];
  normal[0] = sum.n;
  rhs[0] = sum.o;
  if (shape.planar) {
    normal[1] = sum.u;
    normal[2] = sum.v;
    normal[3] = sum.uu;
    normal[4] = sum.uv;
    normal[5] = sum.vv;
    rhs[1] = sum.uo;
    rhs[2] = sum.vo;
  } else {
    const double x = shape.axis_x, y = shape.axis_y;
    normal[1] = x * sum.u + y * sum.v;
    normal[2] = 0;
    normal[3] = x * x * sum.uu + 2 * x * y * sum.uv + y * y * sum.vv;
    normal[4] = 0;
    normal[5] = 1.0;  // unused parameter
    rhs[1] = x * sum.uo + y * sum.vo;
    rhs[2] = 0;
  }
  if (!invertSymmetric3(normal, inverse)) return false;
  beta[0] = inverse[0] * rhs[0] + inverse[1] * rhs[1] + inverse[2] * rhs[2];
  beta[1] = inverse[1] * rhs[0] + inverse[3] * rhs[1] + inverse[4] * rhs[2];
  beta[2] = inverse[2] * rhs[0] + inverse[4] * rhs[1] + inverse[5] * rhs[2];
  return true;
}

// fitOffset's first round when it keeps every point (all offsets within kMinOffsetGatePx of
// each other), from sums taken in one pass over the window, positions relative to the
// point fitted at. The caller then checks the residuals: when every one is within
// kMinResidualGatePx, fitOffset would stop after this round with this result.
class WindowSums {
 public:
  void add(const cv::Point2d& d, double offset) {
    if (n_ == 0) first_offset_ = offset;
    ++n_;
    su_ += d.x;
    sv_ += d.y;
    suu_ += d.x * d.x;
    suv_ += d.x * d.y;
    svv_ += d.y * d.y;
    so_ += offset;
    suo_ += d.x * offset;
    svo_ += d.y * offset;
    lowest_ = std::min(lowest_, offset);
    highest_ = std::max(highest_, offset);
    reach2_ = std::max(reach2_, d.x * d.x + d.y * d.y);
  }

  // False when the offsets spread too far for every point to be kept (decided() false:
  // the robust fit must run) or when fitOffset would fail (decided() true).
  bool solveAllInliers() {
    decided_ = false;
    if (n_ == 0 || highest_ - lowest_ > offsetGateFloor(std::sqrt(reach2_))) return false;
    decided_ = true;
    if (n_ == 1) {
      beta_[0] = first_offset_;
      return true;
    }
    const double count = static_cast<double>(n_);
    const double mean_u = su_ / count, mean_v = sv_ / count;
    const double sxx = suu_ / count - mean_u * mean_u, sxy = suv_ / count - mean_u * mean_v,
                 syy = svv_ / count - mean_v * mean_v;
    const ScatterShape shape = scatterShape(n_, sxx, sxy, syy);
    planar_ = shape.planar;
    axis_x_ = shape.axis_x;
    axis_y_ = shape.axis_y;
    double rhs[3];
    return solveAffine(shape, {count, su_, sv_, suu_, suv_, svv_, so_, suo_, svo_}, inverse_, beta_, rhs);
  }
  bool decided() const { return decided_; }

  // The fitted offset at d (relative to the point fitted at), after solveAllInliers.
  double predict(const cv::Point2d& d) const {
    if (n_ == 1) return beta_[0];
    const double x1 = planar_ ? d.x : axis_x_ * d.x + axis_y_ * d.y;
    const double x2 = planar_ ? d.y : 0.0;
    return beta_[0] + x1 * beta_[1] + x2 * beta_[2];
  }

  // The fit, from the sum of squared residuals over the window.
  LocalFit finish(double ssr) const {
    if (n_ == 1) return {first_offset_, 0.1, 0.0, true};
    const int parameters = planar_ ? 3 : 2;
    const int used = static_cast<int>(n_);
    const int dof = std::max(1, used - parameters);
    LocalFit fit;
    fit.offset = beta_[0];
    fit.rms = std::sqrt(ssr / used);
    fit.sigma = std::sqrt(std::max(ssr / dof, 1e-4) * std::max(inverse_[0], 0.0));
    fit.ok = std::isfinite(fit.offset);
    return fit;
  }

 private:
  size_t n_ = 0;
  double su_ = 0, sv_ = 0, suu_ = 0, suv_ = 0, svv_ = 0, so_ = 0, suo_ = 0, svo_ = 0;
  double first_offset_ = 0;
  double lowest_ = std::numeric_limits<double>::infinity(), highest_ = -std::numeric_limits<double>::infinity();
  double reach2_ = 0;  // the largest squared distance of a position from the point fitted at
  bool planar_ = false, decided_ = false;
  double axis_x_ = 1, axis_y_ = 0;
  double inverse_[6] = {0, 0, 0, 0, 0, 0}, beta_[3] = {0, 0, 0};
};

// Running sums of a seam's measured points for least-squares fits over any run of them in
// constant time: the local fit's longer windows (correspondSeam step 5). Positions
// and offsets are taken relative to the first point's, which keeps the sums' cancellation
// small; points flagged as outliers by the short window's fit are left out.
class MomentPrefix {
 public:
  // Sums over points of 1, u, v, the offset and their products.
  struct Moments {
    double n = 0, u = 0, v = 0, uu = 0, uv = 0, vv = 0, o = 0, uo = 0, vo = 0, oo = 0;
  };

  MomentPrefix(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& offset,
               const std::vector<unsigned char>& inlier) {
    if (!u.empty()) origin_ = {u.front(), v.front(), offset.front()};
    cumulative_.resize(u.size() + 1);
    for (size_t k = 0; k < u.size(); ++k) {
      Moments next = cumulative_[k];
      if (inlier[k]) {
        const double du = u[k] - origin_[0], dv = v[k] - origin_[1], o = offset[k] - origin_[2];
        next.n += 1;
        next.u += du;
        next.v += dv;
        next.uu += du * du;
        next.uv += du * dv;
        next.vv += dv * dv;
        next.o += o;
        next.uo += du * o;
        next.vo += dv * o;
        next.oo += o * o;
      }
      cumulative_[k + 1] = next;
    }
  }

  // Adds the points [from, to) to `sum`.
  void addRange(long from, long to, Moments& sum) const {
    const Moments& a = cumulative_[static_cast<size_t>(from)];
    const Moments& b = cumulative_[static_cast<size_t>(to)];
    sum.n += b.n - a.n;
    sum.u += b.u - a.u;
    sum.v += b.v - a.v;
    sum.uu += b.uu - a.uu;
    sum.uv += b.uv - a.uv;
    sum.vv += b.vv - a.vv;
    sum.o += b.o - a.o;
    sum.uo += b.uo - a.uo;
    sum.vo += b.vo - a.vo;
    sum.oo += b.oo - a.oo;
  }

  // The fit of the summed points at `at` (as fitOffset's model: affine in (u, v) when they
  // spread in 2D, along their main direction otherwise), without outlier rejection.
  std::optional<LocalFit> fitAt(const Moments& sum, cv::Point2d at) const {
    const double n = sum.n;
    if (n < 4) return std::nullopt;
    const double a = at.x - origin_[0], b = at.y - origin_[1];
    // Sums of the positions relative to `at`.
    const double su = sum.u - n * a, sv = sum.v - n * b;
    const double suu = sum.uu - 2 * a * sum.u + n * a * a;
    const double suv = sum.uv - a * sum.v - b * sum.u + n * a * b;
    const double svv = sum.vv - 2 * b * sum.v + n * b * b;
    const double suo = sum.uo - a * sum.o, svo = sum.vo - b * sum.o;
    const double mean_u = su / n, mean_v = sv / n;
    const ScatterShape shape = scatterShapeFast(static_cast<size_t>(n), suu / n - mean_u * mean_u,
                                                suv / n - mean_u * mean_v, svv / n - mean_v * mean_v);
    double inverse[6], beta[3], rhs[3];
    if (!solveAffine(shape, {n, su, sv, suu, suv, svv, sum.o, suo, svo}, inverse, beta, rhs)) return std::nullopt;
    // At the least-squares solution the residuals' sum of squares is oo - beta . rhs.
    const double ssr = std::max(0.0, sum.oo - (beta[0] * rhs[0] + beta[1] * rhs[1] + beta[2] * rhs[2]));
    const double dof = std::max(1.0, n - (shape.planar ? 3 : 2));
    LocalFit fit;
    fit.offset = beta[0] + origin_[2];
    fit.rms = std::sqrt(ssr / n);
    fit.sigma = std::sqrt(std::max(ssr / dof, 1e-4) * std::max(inverse[0], 0.0));
    fit.ok = std::isfinite(fit.offset);
    if (!fit.ok) return std::nullopt;
    return fit;
  }

 private:
  std::array<double, 3> origin_{0, 0, 0};
  std::vector<Moments> cumulative_;
};

LocalFit fitOffset(const std::vector<cv::Point2d>& positions, const std::vector<double>& offsets, cv::Point2d at,
                   FitScratch& scratch, const std::vector<unsigned char>* anchors = nullptr) {
  LocalFit fit;
  const size_t n = positions.size();
  if (n == 0) return fit;
  if (n == 1) {
    fit = {offsets[0], 0.1, 0.0, true};
    return fit;
  }
  auto& inlier = scratch.inlier;
  auto& x1 = scratch.x1;
  auto& x2 = scratch.x2;
  // Start from the points near the median offset (a few wrong matches at a seam's end,
  // with their lever, would otherwise tilt the first fit enough to keep them), with a
  // gate from the median absolute deviation, never below 2 px (the offset's own trend
  // over the window).
  auto& work = scratch.work;
  inlier.resize(n);
  const auto [lowest, highest] = std::minmax_element(offsets.begin(), offsets.end());
  double reach2 = 0;
  for (const auto& p : positions) reach2 = std::max(reach2, (p.x - at.x) * (p.x - at.x) + (p.y - at.y) * (p.y - at.y));
  const double gate_floor = offsetGateFloor(std::sqrt(reach2));
  if (*highest - *lowest <= gate_floor) {
    // Every offset is within the gate's floor of the median: no median needed.
    std::fill(inlier.begin(), inlier.end(), 1);
  } else {
    work.assign(offsets.begin(), offsets.end());
    const double median_offset = medianOf(work);
    double largest_deviation = 0;
    for (size_t k = 0; k < n; ++k) {
      work[k] = std::abs(offsets[k] - median_offset);
      largest_deviation = std::max(largest_deviation, work[k]);
    }
    // When the gate reaches the largest deviation every point is in, whatever the MAD is.
    double gate = largest_deviation;
    if (largest_deviation > gate_floor && !medianAtLeast(work, largest_deviation / kMadGateFactor * (1 + 1e-9))) {
      gate = std::max(gate_floor, kMadGateFactor * medianOf(work));
    }
    for (size_t k = 0; k < n; ++k) inlier[k] = std::abs(offsets[k] - median_offset) <= gate ? 1 : 0;
  }
  // A matched line end (step 4b) is checked on its own and starts in.
  if (anchors != nullptr) {
    for (size_t k = 0; k < n; ++k) inlier[k] = (*anchors)[k] != 0 ? 1 : inlier[k];
  }
  // The model from the starting points' spread: the points the gate left out may be what
  // spread the window in 2D (a line's matched end beside a straight stretch), and a plane
  // through the rest alone is not determined across it.
  const PointScatter starting = scatterOf([&](const auto& visit) {
    for (size_t k = 0; k < n; ++k)
      if (inlier[k]) visit(positions[k]);
  });
  if (starting.count == 0) return fit;
  const ScatterShape& shape = starting.shape;
  const bool planar = shape.planar;
  const double axis_x = shape.axis_x, axis_y = shape.axis_y;
  const int parameters = planar ? 3 : 2;
  // Design rows relative to `at`: (1, du, dv) or (1, along, 0).
  x1.resize(n);
  x2.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const double du = positions[k].x - at.x, dv = positions[k].y - at.y;
    x1[k] = planar ? du : axis_x * du + axis_y * dv;
    x2[k] = planar ? dv : 0.0;
  }
  for (int round = 0; round < 3; ++round) {
    double normal[6] = {0, 0, 0, 0, 0, 0}, rhs[3] = {0, 0, 0};
    int used = 0;
    for (size_t k = 0; k < n; ++k) {
      if (!inlier[k]) continue;
      normal[1] += x1[k];
      normal[2] += x2[k];
      normal[3] += x1[k] * x1[k];
      normal[4] += x1[k] * x2[k];
      normal[5] += x2[k] * x2[k];
      rhs[0] += offsets[k];
      rhs[1] += x1[k] * offsets[k];
      rhs[2] += x2[k] * offsets[k];
      ++used;
    }
    normal[0] = used;
    if (used < parameters) return fit;
    if (!planar) normal[5] = 1.0;  // unused parameter
    double inverse[6];
    if (!invertSymmetric3(normal, inverse)) return fit;
    const double beta[3] = {inverse[0] * rhs[0] + inverse[1] * rhs[1] + inverse[2] * rhs[2],
                            inverse[1] * rhs[0] + inverse[3] * rhs[1] + inverse[4] * rhs[2],
                            inverse[2] * rhs[0] + inverse[4] * rhs[1] + inverse[5] * rhs[2]};
    double ssr = 0;
    for (size_t k = 0; k < n; ++k) {
      if (!inlier[k]) continue;
      const double residual = offsets[k] - (beta[0] + x1[k] * beta[1] + x2[k] * beta[2]);
      ssr += residual * residual;
    }
    const int dof = std::max(1, used - parameters);
    const double sigma2 = ssr / dof;
    fit.offset = beta[0];
    fit.rms = std::sqrt(ssr / used);
    fit.sigma = std::sqrt(std::max(sigma2, 1e-4) * std::max(inverse[0], 0.0));
    fit.ok = std::isfinite(fit.offset);
    // Rejection limit from the inliers' median absolute residual (robust to the outliers
    // still in), never below 0.4 px; when every residual is within 0.4 px all are kept
    // whatever the median, so it is not computed (the usual case).
    auto& residuals = scratch.residuals;
    residuals.resize(n);
    double largest_residual = 0;
    for (size_t k = 0; k < n; ++k) {
      residuals[k] = std::abs(offsets[k] - (beta[0] + x1[k] * beta[1] + x2[k] * beta[2]));
      largest_residual = std::max(largest_residual, residuals[k]);
    }
    double limit = kMinResidualGatePx;
    if (largest_residual > limit) {
      work.clear();
      for (size_t k = 0; k < n; ++k) {
        if (inlier[k]) work.push_back(residuals[k]);
      }
      // Nor when the limit reaches the largest residual, which a count tells.
      limit = medianAtLeast(work, largest_residual / kMadGateFactor * (1 + 1e-9))
                  ? largest_residual
                  : std::max(kMadGateFactor * medianOf(work), kMinResidualGatePx);
    }
    bool changed = false;
    for (size_t k = 0; k < n; ++k) {
      const unsigned char keep = residuals[k] <= limit ? 1 : 0;
      if (keep != inlier[k]) changed = true;
      inlier[k] = keep;
    }
    if (!changed) break;
  }
  return fit;
}

std::optional<SubpixelCrossing> refineTwice(const cv::Mat& grey, bool along_row, int fixed, double start,
                                            SeamProfile profile, const SubpixelOptions& options) {
  auto first = along_row ? measureAlongRow(grey, fixed, start, profile, options)
                         : measureAlongColumn(grey, fixed, start, profile, options);
  if (!first) return std::nullopt;
  // Re-centred on the same pixel, the profile and so the result would be the same.
  if (detail::roundToLong(first->position) == detail::roundToLong(start)) {
    if (std::abs(first->position - start) > options.half_window) return std::nullopt;
    return first;
  }
  auto second = along_row ? measureAlongRow(grey, fixed, first->position, profile, options)
                          : measureAlongColumn(grey, fixed, first->position, profile, options);
  if (!second || std::abs(second->position - start) > options.half_window) return std::nullopt;
  return second;
}

// Sub-pixel column of the other view's crossing at a fractional row.
std::optional<double> refineAtRow(const cv::Mat& grey, double row, double start, SeamProfile profile,
                                  const SubpixelOptions& options) {
  const int row_floor = static_cast<int>(std::floor(row));
  const double fraction = row - row_floor;
  if (fraction < 1e-3 || fraction > 1 - 1e-3) {
    const auto crossing = refineTwice(grey, true, fraction < 1e-3 ? row_floor : row_floor + 1, start, profile, options);
    if (!crossing) return std::nullopt;
    return crossing->position;
  }
  auto a = refineTwice(grey, true, row_floor, start, profile, options);
  auto b = refineTwice(grey, true, row_floor + 1, start, profile, options);
  if (!a || !b) return std::nullopt;
  return (1 - fraction) * a->position + fraction * b->position;
}

struct ReferenceSample {
  cv::Point2d position;
  cv::Point2d normal;
  // Across the seam at `position`: a step's signed grey-level step (crossContrast), a
  // line's weaker flank gradient (subpixel.h; 0 where no line was found).
  double contrast = 0;
  // A step's: the same, between the plate's means 4-10 px out on each side (bandLevel).
  double band_contrast = std::numeric_limits<double>::quiet_NaN();
  // And the two bands' own means: the near side (-normal) and the far side (+normal).
  double near_level = std::numeric_limits<double>::quiet_NaN();
  double far_level = std::numeric_limits<double>::quiet_NaN();
  bool steep = false;
  bool refined = false;       // steep: the column refined along the row
  bool row_refined = false;   // not steep: the row refined along the column
  bool row_smoothed = false;  // and smoothed with neighbours on both sides (see below)
  bool on_seam = true;        // the seam's own profile is there (not a texture edge it touches)
};

double bilinear(const cv::Mat& grey, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= grey.cols || y0 + 1 >= grey.rows) return std::numeric_limits<double>::quiet_NaN();
  const double fx = x - x0, fy = y - y0;
  auto at = [&](int yy, int xx) {
    return grey.depth() == CV_8U ? static_cast<double>(grey.at<uchar>(yy, xx))
                                 : static_cast<double>(grey.at<float>(yy, xx));
  };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
         fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

// y = a + b t + c t^2 with t = x - centre.
struct Quadratic {
  double centre = 0, a = 0, b = 0, c = 0;
  double rms = 0;  // of the points it was fitted on, three degrees of freedom taken
  double at(double x) const {
    const double t = x - centre;
    return a + t * (b + t * c);
  }
  double slope(double x) const { return b + 2 * c * (x - centre); }
};

// Least squares over the points flagged inlier; empty with fewer than `min_used` of them
// (at least 4) or a singular system.
std::optional<Quadratic> fitQuadratic(const std::vector<cv::Point2d>& points, const std::vector<unsigned char>& inlier,
                                      double centre, size_t min_used) {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  size_t used = 0;
  for (size_t k = 0; k < points.size(); ++k) {
    if (!inlier[k]) continue;
    const double t = points[k].x - centre;
    const Eigen::Vector3d row(1.0, t, t * t);
    normal += row * row.transpose();
    rhs += row * points[k].y;
    ++used;
  }
  if (used < std::max<size_t>(min_used, 4)) return std::nullopt;
  const Eigen::LDLT<Eigen::Matrix3d> solver(normal);
  if (solver.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector3d coefficients = solver.solve(rhs);
  Quadratic fit;
  fit.centre = centre;
  fit.a = coefficients[0];
  fit.b = coefficients[1];
  fit.c = coefficients[2];
  double sum = 0;
  for (size_t k = 0; k < points.size(); ++k) {
    const double residual = points[k].y - fit.at(points[k].x);
    if (inlier[k]) sum += residual * residual;
  }
  fit.rms = std::sqrt(sum / static_cast<double>(used - 3));
  return fit;
}

// A seam running near the scanlines, as its rows over the columns near `centre`:
// v(x) = a + b t + c t^2 with t = x - centre (least squares, one round of outlier rejection).
struct RowCurve : Quadratic {
  double min_x = 0, max_x = 0;  // the columns it was fitted on
};

std::optional<RowCurve> fitRowCurve(const std::vector<cv::Point2d>& points, double centre, size_t min_points) {
  constexpr double kMaxRmsPx = 0.3;
  std::vector<unsigned char> inlier(points.size(), 1);
  RowCurve curve;
  for (int round = 0; round < 2; ++round) {
    const auto fit = fitQuadratic(points, inlier, centre, min_points);
    if (!fit) return std::nullopt;
    static_cast<Quadratic&>(curve) = *fit;
    curve.min_x = std::numeric_limits<double>::infinity();
    curve.max_x = -curve.min_x;
    for (size_t k = 0; k < points.size(); ++k) {
      if (!inlier[k]) continue;
      curve.min_x = std::min(curve.min_x, points[k].x);
      curve.max_x = std::max(curve.max_x, points[k].x);
    }
    bool changed = false;
    const double limit = std::max(3.0 * curve.rms, 0.15);
    for (size_t k = 0; k < points.size(); ++k) {
      if (inlier[k] && std::abs(points[k].y - curve.at(points[k].x)) > limit) {
        inlier[k] = 0;
        changed = true;
      }
    }
    if (!changed) break;
  }
  if (!(curve.rms <= kMaxRmsPx)) return std::nullopt;
  return curve;
}

// Where the other view's copy of a seam running near the scanlines crosses the reference
// sample's epipolar row. A row crossing is ill-posed there (the profile along the row is
// long and flat), but the row of the seam is well measured along each column: fit the other
// copy's rows over a span of columns and solve for the column where it meets the epipolar
// row. The error of that column is the row error over the slope, so the seam must not be
// too close to the scanlines (min_slope) and the fit averages the row errors of the span.
std::optional<cv::Point2d> matchShallowCrossing(const cv::Mat& other_grey, const MatchGeometry& geometry, ViewRole role,
                                                const cv::Point2d& reference, const cv::Point2d& reference_tangent,
                                                double predicted_offset, SeamProfile profile,
                                                const SubpixelOptions& subpixel, int half_span, double min_slope) {
  if (std::abs(reference_tangent.x) < 1e-9) return std::nullopt;
  const double reference_slope = reference_tangent.y / reference_tangent.x;
  double centre = reference.x + predicted_offset;
  std::vector<cv::Point2d> rows;
  for (int attempt = 0; attempt < 2; ++attempt) {
    const double centre_row = geometry.otherRow(role, reference, centre);
    rows.clear();
    const int centre_column = static_cast<int>(detail::roundToLong(centre));
    for (int column = centre_column - half_span; column <= centre_column + half_span; ++column) {
      if (column < 0 || column >= other_grey.cols) continue;
      const double start = centre_row + reference_slope * (column - centre);
      const auto v = refineAlongColumn(other_grey, column, start, profile, subpixel);
      if (v && std::abs(*v - start) <= 2.0) rows.emplace_back(column, *v);
    }
    const auto curve = fitRowCurve(rows, centre, static_cast<size_t>(half_span + 1));
    if (!curve) return std::nullopt;
    // Newton on curve(x) = epipolar row(x) (the row moves with x for a PSVS with refraction terms).
    double x = centre, target = centre_row;
    bool converged = false;
    for (int iteration = 0; iteration < 6 && !converged; ++iteration) {
      target = geometry.otherRow(role, reference, x);
      const double slope = curve->slope(x);
      // The same seam seen from the other view keeps its direction (within a factor).
      if (std::abs(slope) < min_slope || slope * reference_slope <= 0 ||
          std::abs(slope) > 2.0 * std::abs(reference_slope) || std::abs(slope) < 0.5 * std::abs(reference_slope)) {
        return std::nullopt;
      }
      const double step = (curve->at(x) - target) / slope;
      x -= step;
      converged = std::abs(step) < 1e-4;
      if (std::abs(x - centre) > 4.0 * half_span) return std::nullopt;
    }
    if (!converged) return std::nullopt;
    // Inside the fitted columns, with half a span on each side: at the copy's end the curve
    // would be extrapolated (and the seam's profile is truncated there).
    const double margin = 0.5 * half_span;
    if (x >= curve->min_x + margin && x <= curve->max_x - margin) {
      return cv::Point2d(x, geometry.otherRow(role, reference, x));
    }
    centre = x;  // outside the fitted span: fit again around the solution
  }
  return std::nullopt;
}

// The mean grey-level step across `position` along `normal` (the far side minus the near
// side) at the distances near..far px; NaN off the image.
double stepAcross(const cv::Mat& grey, const cv::Point2d& position, const cv::Point2d& normal, int near, int far) {
  double sum = 0;
  for (int d = near; d <= far; ++d) {
    sum += bilinear(grey, position.x + d * normal.x, position.y + d * normal.y) -
           bilinear(grey, position.x - d * normal.x, position.y - d * normal.y);
  }
  return sum / (far - near + 1);
}

// Grey-level step across a step edge at `position` along `normal` (signed: the far side
// minus the near side, 2-3 px out, past the anti-aliasing and smoothing). NaN off the image
// and for line profiles.
double crossContrast(const cv::Mat& grey, const cv::Point2d& position, const cv::Point2d& normal, SeamProfile profile) {
  if (profile != SeamProfile::kStep) return std::numeric_limits<double>::quiet_NaN();
  return stepAcross(grey, position, normal, 2, 3);
}

// The plate's mean grey level 4-10 px out from `position` along `direction`. Far minus near
// is a step's grey-level step between the plates on its two sides (the band contrast,
// signed as crossContrast). The seam divides two plates, so this is the plates' difference
// with the texture partly averaged out; a texture edge the edge detector joined to the seam
// has texture of the same mean on both sides, however strong its own gradient.
double bandLevel(const cv::Mat& grey, const cv::Point2d& position, const cv::Point2d& direction) {
  double sum = 0;
  for (int d = kBandNearPx; d <= kBandFarPx; ++d) {
    sum += bilinear(grey, position.x + d * direction.x, position.y + d * direction.y);
  }
  return sum / (kBandFarPx - kBandNearPx + 1);
}

// The line through the last `count` points (total least squares): a point on it and its unit
// direction.
std::pair<cv::Point2d, cv::Point2d> fitLine(const std::deque<cv::Point2d>& points, size_t count) {
  const auto first = points.end() - static_cast<long>(std::min(count, points.size()));
  cv::Point2d centre(0, 0);
  for (auto p = first; p != points.end(); ++p) centre += *p;
  centre /= static_cast<double>(points.end() - first);
  double sxx = 0, sxy = 0, syy = 0;
  for (auto p = first; p != points.end(); ++p) {
    const cv::Point2d d = *p - centre;
    sxx += d.x * d.x;
    sxy += d.x * d.y;
    syy += d.y * d.y;
  }
  const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
  return {centre, {std::cos(angle), std::sin(angle)}};
}

// A step seam keeps one polarity and about one contrast along its length (the plate's
// texture varies it by a fraction); the texture edges an edge detector joins to it (hooks
// at its ends, spurs) do not. Nor does a dark line's skeleton where it runs past the line's
// end into a darker patch of texture (a tail a fifth to a half as strong). Samples below
// half the seam's median contrast, or of the other polarity, are off the seam.
//
// On a step (session 15), where the texture weakens the step for a few rows, a single
// sample's contrast falls below that while the seam's goes on; such a steep sample stays on
// the seam when the mean contrast of the samples within kWeakAlongSamples either side is
// above it and the sample lies within kMaxWeakOffLinePx of the line through its neighbours
// within kWeakLineSamples (a hook leaves that line). The band contrast is the same mean.
// A shallow one is not kept: unmatched in the other view, it takes an extrapolated offset
// at a seam's end (the stereo step arc of texture 5: 6.5 mm off).
constexpr long kWeakAlongSamples = 3;
constexpr long kWeakLineSamples = 4;
constexpr double kMaxWeakOffLinePx = 0.5;
struct SeamContrast {
  double polarity = 1.0;  // the sign of the median contrast
  double strength = 0.0;  // the median of polarity * contrast
  bool onSeam(double contrast) const { return !std::isfinite(contrast) || polarity * contrast >= 0.5 * strength; }
};

// The median of polarity * band_contrast over the samples that have one.
std::optional<double> medianBandContrast(const std::vector<std::vector<ReferenceSample>>& samples, double polarity) {
  std::vector<double> bands;
  for (const auto& polyline : samples)
    for (const auto& sample : polyline)
      if (std::isfinite(sample.band_contrast)) bands.push_back(polarity * sample.band_contrast);
  if (bands.size() < 8) return std::nullopt;
  return medianOf(bands);
}

// With two cameras (`separate_views`) each side's band level is also compared with that
// side's median along the seam: a texture edge joined to the seam beside it has the darker
// plate on both sides, so its bright side is half a step or more too dark however strong
// the texture's own contrast (the stereo step polyline of texture 3: 0.530 / 4.156 mm →
// 0.170 / 0.815). In a complex image each copy's sides also carry the other view, whose
// levels change along the seam: there the rule dropped true seam samples (session 12).
std::optional<SeamContrast> markOffSeamSamples(std::vector<std::vector<ReferenceSample>>& samples,
                                               bool separate_views) {
  std::vector<double> contrasts;
  for (const auto& polyline : samples)
    for (const auto& sample : polyline)
      if (std::isfinite(sample.contrast)) contrasts.push_back(sample.contrast);
  if (contrasts.size() < 8) return std::nullopt;
  SeamContrast seam;
  auto middle = contrasts.begin() + static_cast<long>(contrasts.size() / 2);
  std::nth_element(contrasts.begin(), middle, contrasts.end());
  seam.polarity = *middle >= 0 ? 1.0 : -1.0;
  for (double& c : contrasts) c *= seam.polarity;
  std::nth_element(contrasts.begin(), middle, contrasts.end());
  seam.strength = *middle;
  const std::optional<double> band = medianBandContrast(samples, seam.polarity);
  std::optional<std::pair<double, double>> levels;  // the seam's bright and dark sides' medians
  if (separate_views && band && *band > 0) {
    std::vector<double> bright, dark;
    for (const auto& polyline : samples)
      for (const auto& sample : polyline) {
        if (!std::isfinite(sample.band_contrast)) continue;
        bright.push_back(seam.polarity > 0 ? sample.far_level : sample.near_level);
        dark.push_back(seam.polarity > 0 ? sample.near_level : sample.far_level);
      }
    levels = std::pair{medianOf(bright), medianOf(dark)};
  }
  // Only a step has a band contrast.
  const long along = band ? kWeakAlongSamples : 0;
  std::vector<double> mean_contrast, mean_band;
  for (auto& polyline : samples) {
    const long n = static_cast<long>(polyline.size());
    mean_contrast.assign(polyline.size(), std::numeric_limits<double>::quiet_NaN());
    mean_band.assign(polyline.size(), std::numeric_limits<double>::quiet_NaN());
    for (long i = 0; i < n; ++i) {
      double contrast_sum = 0, band_sum = 0;
      int contrast_count = 0, band_count = 0;
      for (long j = std::max(0L, i - along); j <= std::min(n - 1, i + along); ++j) {
        if (std::isfinite(polyline[j].contrast)) {
          contrast_sum += polyline[j].contrast;
          ++contrast_count;
        }
        if (std::isfinite(polyline[j].band_contrast)) {
          band_sum += polyline[j].band_contrast;
          ++band_count;
        }
      }
      if (std::isfinite(polyline[i].contrast)) mean_contrast[i] = contrast_sum / contrast_count;
      if (std::isfinite(polyline[i].band_contrast)) mean_band[i] = band_sum / band_count;
    }
    // A weak steep sample on the line through its neighbours.
    auto onNeighboursLine = [&](long i) {
      std::deque<cv::Point2d> neighbours;
      for (long j = std::max(0L, i - kWeakLineSamples); j <= std::min(n - 1, i + kWeakLineSamples); ++j) {
        if (j != i) neighbours.push_back(polyline[j].position);
      }
      if (neighbours.size() < static_cast<size_t>(kWeakLineSamples + 2)) return false;
      const auto [centre, direction] = fitLine(neighbours, neighbours.size());
      const cv::Point2d from_centre = polyline[i].position - centre;
      return std::abs(from_centre.x * direction.y - from_centre.y * direction.x) <= kMaxWeakOffLinePx;
    };
    for (long i = 0; i < n; ++i) {
      auto& sample = polyline[i];
      if (!seam.onSeam(sample.contrast) &&
          !(along > 0 && sample.steep && seam.onSeam(mean_contrast[i]) && onNeighboursLine(i))) {
        sample.on_seam = false;
      }
      if (band && *band > 0 && std::isfinite(sample.band_contrast) &&
          seam.polarity * mean_band[i] < kMinBandShare * *band) {
        sample.on_seam = false;
      }
      if (levels && std::isfinite(sample.band_contrast)) {
        const double bright = seam.polarity > 0 ? sample.far_level : sample.near_level;
        const double dark = seam.polarity > 0 ? sample.near_level : sample.far_level;
        if (bright < levels->first - kMaxSideLevelShare * *band || dark > levels->second + kMaxSideLevelShare * *band) {
          sample.on_seam = false;
        }
      }
    }
  }
  return seam;
}

// At a seam's free end an edge detector often leaves the seam onto the texture (Canny
// joins a texture edge where a corner is broken or near the plate's outline), and there the
// step's contrast fades before the edge ends: 40-80 % of the seam's median where the stereo
// step square's loop is broken at a corner, against 80-120 % along it. From each end pixel
// with a single neighbour in the seam, samples are off the seam up to the first one at
// kEndShare of the median, when there is one within kMaxEndTrim samples.
void trimWeakEnds(const std::vector<OrderedPolyline>& ordered, const RowColumns& seam_rows,
                  std::vector<std::vector<ReferenceSample>>& samples, const SeamContrast& seam) {
  constexpr double kEndShare = 0.8;
  constexpr size_t kMaxEndTrim = 15;
  auto neighbours = [&](cv::Point p) {
    int count = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      const auto row = seam_rows.row(p.y + dy);
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx != 0 || dy != 0) && std::binary_search(row.begin(), row.end(), p.x + dx)) ++count;
      }
    }
    return count;
  };
  auto strong = [&](const ReferenceSample& sample) {
    return sample.on_seam && std::isfinite(sample.contrast) &&
           seam.polarity * sample.contrast >= kEndShare * seam.strength;
  };
  for (size_t k = 0; k < ordered.size(); ++k) {
    const auto& pixels = ordered[k].pixels;
    auto& polyline = samples[k];
    const size_t n = polyline.size();
    if (ordered[k].closed || n < 2 * kMaxEndTrim) continue;
    for (bool from_front : {true, false}) {
      if (neighbours(from_front ? pixels.front() : pixels.back()) != 1) continue;
      auto at = [&](size_t step) -> ReferenceSample& { return polyline[from_front ? step : n - 1 - step]; };
      size_t first_strong = 0;
      while (first_strong < kMaxEndTrim && !strong(at(first_strong))) ++first_strong;
      if (first_strong == kMaxEndTrim) continue;
      for (size_t step = 0; step < first_strong; ++step) at(step).on_seam = false;
    }
  }
}

// Where the plate's texture out-gradients a step seam for a row or two, the strongest
// gradient near the edge pixel is the texture's, 2-4 px beside the seam (stereo step
// square: two such pairs of rows, 1.1-1.4 mm off); a dark patch of texture touching a dark
// line bulges its crossings 1-1.5 px sideways over 3-4 rows (the weld scene's arc, 2.35 mm
// off through the CLI). Where the seam is smooth on both sides (its neighbours' columns fit
// a parabola in the row within kMaxSideRmsPx, after two rounds of rejecting those more than
// 1 px off), a sample more than kMaxJumpPx from the parabola is suspect. A step is measured
// again close to the parabola and is off the seam without a feature of its polarity and
// contrast there. A line's crossing is the midpoint of its flanks wherever the search
// starts, so it is not measured again: it keeps its position but is not matched (the
// neighbours' fit gives its offset); it is not dropped, because near a polyline's corner a
// line sample can be right and still off the parabola.
void remeasureLateralJumps(const cv::Mat& grey, const std::vector<OrderedPolyline>& ordered,
                           std::vector<std::vector<ReferenceSample>>& samples, const SeamContrast& seam,
                           SeamProfile profile) {
  constexpr long kHalfSpan = 10;  // neighbours on each side along the seam
  constexpr int kRounds = 3;      // fits: the last without the neighbours the earlier ones rejected
  constexpr double kMaxSideRmsPx = 0.5, kMaxJumpPx = 1.0, kMaxRemeasureShiftPx = 1.0;
  const SubpixelOptions narrow{2};
  for (size_t k = 0; k < ordered.size(); ++k) {
    auto& polyline = samples[k];
    const long n = static_cast<long>(polyline.size());
    auto usable = [](const ReferenceSample& sample) { return sample.steep && sample.refined && sample.on_seam; };
    std::vector<std::optional<double>> predicted(static_cast<size_t>(n));
    std::vector<cv::Point2d> rows;  // (row - sample's row, column), reused sample to sample
    std::vector<unsigned char> inlier;
    for (long i = 0; i < n; ++i) {
      const ReferenceSample& sample = polyline[static_cast<size_t>(i)];
      if (!usable(sample)) continue;
      rows.clear();
      int before = 0, after = 0;
      for (long j = i - kHalfSpan; j <= i + kHalfSpan; ++j) {
        long index = j;
        if (ordered[k].closed) index = ((j % n) + n) % n;
        if (j == i || index < 0 || index >= n) continue;
        const ReferenceSample& neighbour = polyline[static_cast<size_t>(index)];
        // Two pixels of one row refine to one crossing: the sample's own row is not a neighbour.
        if (!usable(neighbour) || neighbour.position.y == sample.position.y) continue;
        rows.emplace_back(neighbour.position.y - sample.position.y, neighbour.position.x);
        (j < i ? before : after) += 1;
      }
      if (std::min(before, after) < 3) continue;
      // Least squares, then again without the neighbours more than 1 px off, until they
      // settle (a fit on the same neighbours is the same fit).
      inlier.assign(rows.size(), 1);
      std::optional<Quadratic> fit;
      for (int round = 0; round < kRounds; ++round) {
        auto next = fitQuadratic(rows, inlier, 0.0, 5);
        if (!next) break;
        fit = next;
        bool changed = false;
        for (size_t q = 0; round + 1 < kRounds && q < rows.size(); ++q) {
          const unsigned char keep = std::abs(rows[q].y - fit->at(rows[q].x)) <= 1.0 ? 1 : 0;
          changed = changed || keep != inlier[q];
          inlier[q] = keep;
        }
        if (!changed) break;
      }
      if (fit && std::isfinite(fit->a) && fit->rms <= kMaxSideRmsPx &&
          std::abs(sample.position.x - fit->a) > kMaxJumpPx) {
        predicted[static_cast<size_t>(i)] = fit->a;
      }
    }
    // Measured again after every prediction is made, so one correction does not feed another.
    for (long i = 0; i < n; ++i) {
      if (!predicted[static_cast<size_t>(i)]) continue;
      ReferenceSample& sample = polyline[static_cast<size_t>(i)];
      if (profile != SeamProfile::kStep) {
        sample.refined = false;  // kept where it is, not matched
        continue;
      }
      const double expected = *predicted[static_cast<size_t>(i)];
      const auto again =
          measureAlongRow(grey, static_cast<int>(detail::roundToLong(sample.position.y)), expected, profile, narrow);
      const cv::Point2d moved(again ? again->position : expected, sample.position.y);
      const double contrast = crossContrast(grey, moved, sample.normal, profile);
      if (again && std::abs(again->position - expected) <= kMaxRemeasureShiftPx && seam.onSeam(contrast) &&
          std::isfinite(contrast)) {
        sample.position = moved;
        sample.contrast = contrast;
      } else {
        sample.on_seam = false;
      }
    }
  }
}

bool inSeam(const RowColumns& seam_rows, cv::Point p) {
  const auto row = seam_rows.row(p.y);
  return std::binary_search(row.begin(), row.end(), p.x);
}

// A free end of the seam: no seam pixel within 2 px lies ahead of it (along `outward`, a
// unit vector). A count of neighbours does not tell: Canny's edge can be 2 px thick.
bool isFreeEnd(const RowColumns& seam_rows, cv::Point end, cv::Point2d outward) {
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx)
      if (dx * outward.x + dy * outward.y > 0.7 && inSeam(seam_rows, {end.x + dx, end.y + dy})) return false;
  return true;
}

// Where the edge image loses a seam before its end (Canny's hysteresis drops a stretch the
// texture weakens; the band the operator erased around the plate's outline), the grey image
// usually still has it. From each free end of an open polyline the seam is followed on the
// grey image, a row at a time where it is steep and a column at a time where it is not.
// A crossing is the seam's when it lies within kExtendGatePx (across the seam) of the line
// through the last kExtendPredictPoints crossings or of the line through the last
// kExtendFitPoints, has the polarity of the seam's last kExtendFitPoints pixels and
// kExtendMinContrast..kExtendMaxContrast of their median contrast, and the grey levels on
// both sides stay within kExtendMaxLevelChange of that contrast from theirs. The contrast is
// the mean over kExtendAlongPx either side along the line (session 15): the texture moves
// a single crossing's contrast by as much as a weak step's own (0.2-1.0 of the end's), and
// the trace stopped there. The levels are the crossing's own: averaged along, they lag
// where one side turns into the background. The short line
// follows a bend; the long one a straight seam, whose crossings the texture moves by a few
// tenths of a pixel each, which tilts the short line by as much per row. The upper bound and
// the levels stop it where the seam meets the plate's outline (a stronger step, and the
// background on one side); a weaker stretch ends it after kExtendMaxMisses rows, and another
// piece of the seam within kExtendBesidePx ends it at once (the ordering bridges that gap;
// run on beside the piece, the trace drifts onto the texture). A seam does not bend by more
// than kExtendMaxBendDeg between its long lines kExtendFitPoints crossings apart (an arc of
// 35 px radius would); a trace that does has left it, for the stronger step of the plate's
// outline where the seam's end meets it, and its last kExtendBendTrimmed crossings are
// dropped with the bend.
//
// Where a trace ends on misses, the seam may turn a corner (a step polyline's or square's,
// session 16): from kTurnBackPx before to kTurnAheadPx past the trace's end, the direction
// kTurnMinDeg..kTurnMaxDeg to either side whose next kTurnStartPx..kTurnLengthPx px keep the
// seam's polarity about the travel, contrast and side levels (their means within
// kTurnMaxLevelChange of the contrast; a seam divides the same two plates past a corner),
// with at most a quarter of them below kTurnMinSampleContrast, and kTurnMinCrossings
// crossings on its line. The grey level straight on past a corner is the outer plate's;
// past a seam's end on the plate's outline it is the background's, and the outline passes
// the other tests: within kTurnMaxAheadChange of the outer level, or no turn. The strongest
// such direction is followed as above; a turned trace that runs into the seam within
// kTurnMinSteps crossings went across the plate along a texture edge and is undone.
//
// Before turning, a trace that ended on misses tries to bridge a weak stretch: the path over
// the next kBridgeLengthPx px, within kBridgeHalfLanes quarter pixels to either side of the
// trace's line and moving at most a quarter pixel sideways per pixel along, with the most
// contrast of the seam's polarity (dynamic programming). It is taken when each half keeps
// kBridgeMinHalfContrast..kExtendMaxContrast of the seam's contrast and its side levels
// within kTurnMaxLevelChange, and the whole kExtendMinContrast..kBridgeMaxContrast (the
// plate's outline, a stronger step with the background on one side, does not); its last
// kBridgeTrimmedPx px, which may run on past a corner, are left to the trace, which goes on
// from the path. After a bend the bridge starts where the bend's crossings were dropped,
// along the seam's long line before it. Bridges and turns together: up to kMaxRestarts an
// end. Returns the pixels added (8-connected to the ends).
constexpr size_t kExtendFitPoints = 12;
constexpr double kExtendGatePx = 1.0;
constexpr double kExtendMinContrast = 0.6;
constexpr double kExtendMaxContrast = 1.5;
constexpr int kExtendMaxOnSeam = 3;
constexpr int kExtendMaxMisses = 3;
constexpr double kExtendMaxLevelChange = 0.6;
constexpr size_t kExtendTrimmed = 1;
constexpr size_t kExtendPredictPoints = 6;
constexpr int kExtendBesidePx = 2;
constexpr int kExtendAlongPx = 3;
constexpr double kExtendMaxBendDeg = 20.0;
constexpr size_t kExtendBendTrimmed = 8;
constexpr int kMaxRestarts = 8;
constexpr int kBridgeLengthPx = 24, kBridgeHalfLanes = 16;
constexpr double kBridgeMinHalfContrast = 0.5;
constexpr double kBridgeMaxContrast = 1.25;
constexpr int kBridgeTrimmedPx = 8;
constexpr int kTurnBackPx = 2, kTurnAheadPx = 5;  // the corner's place about the trace's end
constexpr int kTurnMinDeg = 45, kTurnMaxDeg = 135, kTurnStepDeg = 5;
constexpr int kTurnStartPx = 3, kTurnLengthPx = 18;
constexpr double kTurnMinSampleContrast = 0.3;
constexpr double kTurnMaxLevelChange = 0.5;
constexpr size_t kTurnMinCrossings = 11;
constexpr size_t kTurnMinSteps = 12;
constexpr int kAheadPx = 8, kAheadHalfPx = 3;
constexpr double kTurnMaxAheadChange = 0.3;
std::vector<cv::Point> followSeamEnds(const cv::Mat& grey, const std::vector<OrderedPolyline>& ordered,
                                      const RowColumns& seam_rows, SeamProfile profile, const SubpixelOptions& subpixel,
                                      int max_steps) {
  std::vector<cv::Point> added;
  const int margin = subpixel.half_window + 2;
  auto measure = [&](cv::Point pixel, bool steep, double start) -> std::optional<cv::Point2d> {
    const auto crossing = refineTwice(grey, steep, steep ? pixel.y : pixel.x, start, profile, subpixel);
    if (!crossing) return std::nullopt;
    return steep ? cv::Point2d(crossing->position, pixel.y) : cv::Point2d(pixel.x, crossing->position);
  };
  auto rounded = [](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  };
  auto insideMargin = [&](const cv::Point2d& p) {
    return p.x >= margin && p.y >= margin && p.x < grey.cols - margin && p.y < grey.rows - margin;
  };
  // Where the line through `centre` along `direction` crosses row (steep) or column `next`,
  // and the pixel there.
  auto lineAt = [](const cv::Point2d& centre, const cv::Point2d& direction, bool steep, int next) {
    return steep ? centre.x + direction.x * (next - centre.y) / direction.y
                 : centre.y + direction.y * (next - centre.x) / direction.x;
  };
  auto pixelAt = [](bool steep, int next, double crossing) {
    const int rounded_crossing = static_cast<int>(std::lround(crossing));
    return steep ? cv::Point(rounded_crossing, next) : cv::Point(next, rounded_crossing);
  };
  // The grey levels 2-3 px on either side of the seam (a step's two surfaces).
  auto sideLevels = [&](const cv::Point2d& at, const cv::Point2d& normal) {
    std::pair<double, double> levels{0, 0};
    for (double d : {2.0, 3.0}) {
      levels.first += 0.5 * bilinear(grey, at.x - d * normal.x, at.y - d * normal.y);
      levels.second += 0.5 * bilinear(grey, at.x + d * normal.x, at.y + d * normal.y);
    }
    return levels;
  };
  // The pixels from `from` (excluded) to `to`, 8-connected, that are not the seam's already.
  auto addLine = [&](cv::Point from, cv::Point to) {
    cv::LineIterator line(from, to, 8);
    for (int i = 0; i < line.count; ++i, ++line) {
      if (i > 0 && !inSeam(seam_rows, line.pos())) added.push_back(line.pos());
    }
  };
  for (const auto& polyline : ordered) {
    if (polyline.closed || polyline.pixels.size() < kExtendFitPoints) continue;
    for (const bool at_back : {false, true}) {
      const size_t n = polyline.pixels.size();
      const cv::Point polyline_end = at_back ? polyline.pixels.back() : polyline.pixels.front();
      // The last pixels toward the end, measured across the seam.
      const cv::Point2d chord =
          cv::Point2d(polyline_end) -
          cv::Point2d(at_back ? polyline.pixels[n - kExtendFitPoints] : polyline.pixels[kExtendFitPoints - 1]);
      const double chord_length = std::hypot(chord.x, chord.y);
      if (chord_length < 0.5 * kExtendFitPoints) continue;
      const cv::Point2d outward = chord / chord_length;
      // orderSeam's walk can stop short of the last pixels of a 2 px thick edge: go on to
      // them. Seam pixels still ahead after that: not a free end (a junction, a loop).
      cv::Point end = polyline_end;
      for (size_t step = 0; step < kExtendFitPoints / 2 && !isFreeEnd(seam_rows, end, outward); ++step) {
        cv::Point ahead = end;
        double farthest = 0;
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx)
            if (dx * outward.x + dy * outward.y > farthest && inSeam(seam_rows, {end.x + dx, end.y + dy})) {
              farthest = dx * outward.x + dy * outward.y;
              ahead = {end.x + dx, end.y + dy};
            }
        end = ahead;
      }
      if (!isFreeEnd(seam_rows, end, outward)) continue;
      bool steep = std::abs(chord.y) >= 0.5 * chord_length;
      std::deque<cv::Point2d> recent;
      std::vector<double> contrasts, minus_levels, plus_levels;
      const cv::Point2d chord_normal(-chord.y / chord_length, chord.x / chord_length);
      for (size_t k = 0; k < kExtendFitPoints; ++k) {
        const cv::Point p =
            at_back ? polyline.pixels[n - kExtendFitPoints + k] : polyline.pixels[kExtendFitPoints - 1 - k];
        const auto m = measure(p, steep, steep ? p.x : p.y);
        if (!m) continue;
        recent.push_back(*m);
        contrasts.push_back(crossContrast(grey, *m, chord_normal, profile));
        const auto levels = sideLevels(*m, chord_normal);
        minus_levels.push_back(levels.first);
        plus_levels.push_back(levels.second);
      }
      if (end != polyline_end) {
        if (const auto m = measure(end, steep, steep ? end.x : end.y)) {
          recent.push_back(*m);
          if (recent.size() > kExtendFitPoints) recent.pop_front();
        }
      }
      if (recent.size() < kExtendFitPoints * 2 / 3) continue;
      const double polarity = medianOf(contrasts) < 0 ? -1.0 : 1.0;
      for (double& c : contrasts) c *= polarity;
      const double seam_contrast = medianOf(contrasts);
      if (!(seam_contrast > 0)) continue;
      const double minus_level = medianOf(minus_levels), plus_level = medianOf(plus_levels);
      cv::Point previous = end;
      cv::Point2d current = recent.back();
      cv::Point2d previous_direction = chord, seam_normal = chord_normal;
      const double min_bend_cosine = std::cos(kExtendMaxBendDeg * CV_PI / 180.0);
      // Where the seam meets the plate's outline, one side turns into the background.
      auto levelsWithin = [&](const cv::Point2d& at, const cv::Point2d& normal) {
        const auto [minus, plus] = sideLevels(at, normal);
        const double allowed = kExtendMaxLevelChange * seam_contrast;
        return std::abs(minus - minus_level) <= allowed && std::abs(plus - plus_level) <= allowed;
      };
      auto contrastWithin = [&](double contrast) {
        return contrast >= kExtendMinContrast * seam_contrast && contrast <= kExtendMaxContrast * seam_contrast;
      };
      // A corner: the step goes on from near the trace's end in another direction, with the
      // same plates on the same sides of the travel (a seam divides two plates), so the same
      // polarity about the travel and the same side levels.
      struct Turned {
        cv::Point2d direction, normal;
        std::vector<cv::Point2d> crossings;
      };
      // The mean grey level of a square kAheadHalfPx around kAheadPx on from `corner`.
      auto aheadLevel = [&](const cv::Point2d& corner, const cv::Point2d& along) {
        const cv::Point2d centre = corner + kAheadPx * along;
        double sum = 0;
        for (int dy = -kAheadHalfPx; dy <= kAheadHalfPx; ++dy)
          for (int dx = -kAheadHalfPx; dx <= kAheadHalfPx; ++dx) sum += bilinear(grey, centre.x + dx, centre.y + dy);
        return sum / ((2 * kAheadHalfPx + 1) * (2 * kAheadHalfPx + 1));
      };
      auto turnCorner = [&](const cv::Point2d& at, const cv::Point2d& travel) -> std::optional<Turned> {
        std::optional<Turned> best;
        double best_contrast = 0;
        const cv::Point2d along = travel / std::hypot(travel.x, travel.y);
        constexpr int samples = kTurnLengthPx - kTurnStartPx + 1;
        const double allowed = kTurnMaxLevelChange * seam_contrast;
        for (int overshoot = -kTurnBackPx; overshoot <= kTurnAheadPx; ++overshoot) {
          const cv::Point2d corner = at + overshoot * along;
          const double ahead_level = aheadLevel(corner, along);
          for (int angle = kTurnMinDeg; angle <= kTurnMaxDeg; angle += kTurnStepDeg) {
            for (const int side : {-1, 1}) {
              const double radians = side * angle * CV_PI / 180.0;
              const cv::Point2d ray(along.x * std::cos(radians) - along.y * std::sin(radians),
                                    along.x * std::sin(radians) + along.y * std::cos(radians));
              const cv::Point2d normal(-ray.y, ray.x);
              double contrast_sum = 0, minus_sum = 0, plus_sum = 0;
              int weak = 0;
              bool inside = true;
              for (int t = kTurnStartPx; t <= kTurnLengthPx && inside; ++t) {
                const cv::Point2d p = corner + t * ray;
                inside = insideMargin(p);
                if (!inside) break;
                const double contrast = polarity * crossContrast(grey, p, normal, profile);
                contrast_sum += contrast;
                if (contrast < kTurnMinSampleContrast * seam_contrast) ++weak;
                const auto [minus, plus] = sideLevels(p, normal);
                minus_sum += minus;
                plus_sum += plus;
              }
              if (!inside || weak > samples / 4) continue;
              const double contrast = contrast_sum / samples;
              if (!contrastWithin(contrast) || contrast <= best_contrast) continue;
              if (std::abs(minus_sum / samples - minus_level) > allowed ||
                  std::abs(plus_sum / samples - plus_level) > allowed)
                continue;
              // Straight on past a corner lies the plate on its outer side; past the seam's end
              // on the plate's outline, the background.
              const double outer_level = ray.dot(seam_normal) > 0 ? minus_level : plus_level;
              if (!(std::abs(ahead_level - outer_level) <= kTurnMaxAheadChange * seam_contrast)) continue;
              // The crossings along the new side, a row (or column) at a time, each within
              // the gate of the ray.
              Turned candidate{ray, normal, {}};
              const bool steep = std::abs(ray.y) >= 0.5;
              const double sign = (steep ? ray.y : ray.x) > 0 ? 1.0 : -1.0;
              for (int t = kTurnStartPx; t <= kTurnLengthPx; ++t) {
                const int next =
                    static_cast<int>(std::lround(steep ? corner.y : corner.x)) + static_cast<int>(sign) * t;
                const double predicted = lineAt(corner, ray, steep, next);
                const auto m = measure(pixelAt(steep, next, predicted), steep, predicted);
                if (m && std::abs((*m - corner).dot(normal)) <= kExtendGatePx) candidate.crossings.push_back(*m);
              }
              if (candidate.crossings.size() < kTurnMinCrossings) continue;
              best_contrast = contrast;
              best = std::move(candidate);
            }
          }
        }
        return best;
      };
      size_t turn_mark = added.size();  // the size of `added` before the last turn
      int steps_taken = 0;              // rows or columns followed from this end, max_steps at most
      bool last_was_turn = false;
      // Past a weak stretch: the path of the step over the next kBridgeLengthPx px that keeps
      // the most contrast (dynamic programming over lateral offsets), taken when its mean
      // contrast and levels are the seam's.
      auto bridgeAhead = [&](const cv::Point2d& at, const cv::Point2d& travel) -> std::optional<Turned> {
        const cv::Point2d along = travel / std::hypot(travel.x, travel.y);
        cv::Point2d across(-along.y, along.x);
        if (across.dot(seam_normal) < 0) across = -across;
        constexpr int lanes = 2 * kBridgeHalfLanes + 1;
        constexpr double lane_px = 0.25;
        std::vector<double> score((kBridgeLengthPx + 1) * lanes, -1e18);
        std::vector<signed char> from((kBridgeLengthPx + 1) * lanes, 0);
        score[kBridgeHalfLanes] = 0;
        auto at_cell = [&](int k, int j) { return at + k * along + (j - kBridgeHalfLanes) * lane_px * across; };
        for (int k = 1; k <= kBridgeLengthPx; ++k) {
          for (int j = 0; j < lanes; ++j) {
            const cv::Point2d p = at_cell(k, j);
            if (!insideMargin(p)) return std::nullopt;
            double best_before = -1e18;
            signed char best_step = 0;
            for (int dj = -1; dj <= 1; ++dj) {
              if (j + dj < 0 || j + dj >= lanes) continue;
              if (score[(k - 1) * lanes + j + dj] > best_before) {
                best_before = score[(k - 1) * lanes + j + dj];
                best_step = static_cast<signed char>(dj);
              }
            }
            score[k * lanes + j] = best_before + polarity * crossContrast(grey, p, across, profile);
            from[k * lanes + j] = best_step;
          }
        }
        int best_lane = 0;
        for (int j = 1; j < lanes; ++j)
          if (score[kBridgeLengthPx * lanes + j] > score[kBridgeLengthPx * lanes + best_lane]) best_lane = j;
        std::vector<cv::Point2d> path(kBridgeLengthPx + 1);
        std::vector<double> contrasts(kBridgeLengthPx + 1, 0);
        for (int k = kBridgeLengthPx, j = best_lane; k >= 0; --k) {
          path[k] = at_cell(k, j);
          if (k > 0) contrasts[k] = score[k * lanes + j] - score[(k - 1) * lanes + j + from[k * lanes + j]];
          j += k > 0 ? from[k * lanes + j] : 0;
        }
        // Each half of the path keeps the seam's contrast and side levels; the plate's outline
        // (a stronger step, the background on one side) does not.
        const int half = kBridgeLengthPx / 2;
        const double allowed = kTurnMaxLevelChange * seam_contrast;
        double total = 0;
        for (int part = 0; part < 2; ++part) {
          double contrast_sum = 0, minus_sum = 0, plus_sum = 0;
          const int first = part == 0 ? 1 : half + 1, last = part == 0 ? half : kBridgeLengthPx;
          for (int k = first; k <= last; ++k) {
            contrast_sum += contrasts[k];
            const auto [minus, plus] = sideLevels(path[k], across);
            minus_sum += minus;
            plus_sum += plus;
          }
          const int count = last - first + 1;
          total += contrast_sum;
          if (contrast_sum / count < kBridgeMinHalfContrast * seam_contrast ||
              contrast_sum / count > kExtendMaxContrast * seam_contrast ||
              std::abs(minus_sum / count - minus_level) > allowed || std::abs(plus_sum / count - plus_level) > allowed)
            return std::nullopt;
        }
        const double mean = total / kBridgeLengthPx;
        if (mean < kExtendMinContrast * seam_contrast || mean > kBridgeMaxContrast * seam_contrast) return std::nullopt;
        cv::Point2d direction = path[kBridgeLengthPx] - path[kBridgeLengthPx - kExtendFitPoints];
        direction /= std::hypot(direction.x, direction.y);
        cv::Point2d normal(-direction.y, direction.x);
        if (normal.dot(across) < 0) normal = -normal;
        // The path's last px may run on past a corner: the trace goes on from before them.
        return Turned{direction, normal, std::vector<cv::Point2d>(path.begin() + 1, path.end() - kBridgeTrimmedPx)};
      };
      for (int turn = 0;; ++turn) {
        int on_seam_run = 0, misses = 0;
        std::vector<size_t> step_ends{added.size()};  // the size of `added` after each step
        std::vector<cv::Point2d> crossings{current};  // the crossing after each step
        // The long line's direction after each step, from the end's own crossings on.
        std::vector<cv::Point2d> long_directions{fitLine(recent, kExtendFitPoints).second};
        // Why the trace stopped: the image's margin or max_steps unless one of the others.
        enum class Stop { kLimit, kMissed, kBent, kSeam } stop = Stop::kLimit;
        for (; steps_taken < max_steps; ++steps_taken) {
          // A line through the last few crossings: short enough to follow a bend.
          auto [centre, direction] = fitLine(recent, kExtendPredictPoints);
          if (direction.dot(previous_direction) < 0) direction = -direction;
          previous_direction = direction;
          steep = std::abs(direction.y) >= 0.5;
          // The next row (or column), and the crossing the line predicts there.
          const int next = static_cast<int>(std::lround(steep ? current.y : current.x)) +
                           ((steep ? direction.y : direction.x) > 0 ? 1 : -1);
          const double predicted = lineAt(centre, direction, steep, next);
          const auto [long_centre, long_direction] = fitLine(recent, kExtendFitPoints);
          const double long_predicted = lineAt(long_centre, long_direction, steep, next);
          const cv::Point pixel = pixelAt(steep, next, predicted);
          if (!insideMargin(pixel)) break;
          // The normal keeps the side it had, so a step's contrast keeps its sign.
          cv::Point2d normal(-direction.y, direction.x);
          if (normal.dot(seam_normal) < 0) normal = -normal;
          seam_normal = normal;
          const auto m = measure(pixel, steep, predicted);
          // The gate is across the seam: a miss along the row of a 45 deg seam is 0.7 of it.
          auto withinGate = [&](double prediction) {
            return std::abs(((steep ? m->x : m->y) - prediction) * (steep ? direction.y : direction.x)) <=
                   kExtendGatePx;
          };
          auto meanContrastAlong = [&](const cv::Point2d& at) {
            double sum = 0;
            for (int t = -kExtendAlongPx; t <= kExtendAlongPx; ++t) {
              sum += crossContrast(grey, at + t * direction, normal, profile);
            }
            return sum / (2 * kExtendAlongPx + 1);
          };
          const bool found = m &&
                             (withinGate(predicted) || (std::isfinite(long_predicted) && withinGate(long_predicted))) &&
                             contrastWithin(polarity * meanContrastAlong(*m)) && levelsWithin(*m, normal);
          if (!found) {
            // A row or two where the texture hides the step: on along the curve.
            if (++misses > kExtendMaxMisses) {
              stop = Stop::kMissed;
              break;
            }
            current = steep ? cv::Point2d(predicted, next) : cv::Point2d(next, predicted);
            continue;
          }
          misses = 0;
          const cv::Point reached = rounded(*m);
          if (std::find(added.begin(), added.end(), reached) != added.end()) {
            stop = Stop::kSeam;
            break;
          }
          // Another piece of the seam beside the crossing (not the end the trace started from).
          bool beside_other_piece = false;
          for (int dy = -kExtendBesidePx; dy <= kExtendBesidePx && !beside_other_piece; ++dy) {
            for (int dx = -kExtendBesidePx; dx <= kExtendBesidePx && !beside_other_piece; ++dx) {
              const cv::Point q(reached.x + dx, reached.y + dy);
              beside_other_piece =
                  inSeam(seam_rows, q) && std::max(std::abs(q.x - end.x), std::abs(q.y - end.y)) > 2 * kExtendBesidePx;
            }
          }
          if (beside_other_piece) {
            stop = Stop::kSeam;
            break;
          }
          // A few pixels of the seam's own edge on the way (what an edge detector kept of a
          // weak stretch) are passed; running along it, the seam has closed on itself.
          on_seam_run = inSeam(seam_rows, reached) ? on_seam_run + 1 : 0;
          if (on_seam_run > kExtendMaxOnSeam) {
            stop = Stop::kSeam;
            break;
          }
          addLine(previous, reached);
          previous = reached;
          current = *m;
          recent.push_back(current);
          if (recent.size() > kExtendFitPoints) recent.pop_front();
          step_ends.push_back(added.size());
          crossings.push_back(current);
          long_directions.push_back(fitLine(recent, kExtendFitPoints).second);
          if (long_directions.size() > kExtendFitPoints &&
              std::abs(long_directions.back().dot(long_directions[long_directions.size() - 1 - kExtendFitPoints])) <
                  min_bend_cosine) {
            stop = Stop::kBent;
            break;
          }
        }
        // The last crossings before the trace stopped are where the step fades into what
        // stopped it (the plate's outline, the texture): dropped; after a bend, the bend too.
        const bool bent = stop == Stop::kBent;
        const size_t trimmed = bent ? kExtendBendTrimmed : kExtendTrimmed;
        const size_t kept = step_ends.size() > trimmed ? step_ends.size() - 1 - trimmed : 0;
        added.resize(step_ends[kept]);
        // A turn that runs into the seam soon after was across the plate to another side of
        // it, along a texture edge: undone.
        if (turn > 0 && last_was_turn && stop == Stop::kSeam && kept < kTurnMinSteps) {
          added.resize(turn_mark);
          break;
        }
        if (!(stop == Stop::kMissed || bent) || turn >= kMaxRestarts) break;
        // Where the step ends, a weak stretch may be bridged or a polyline's corner turn it
        // (session 16); past a bend, only bridged.
        const cv::Point2d trace_end = crossings[kept];
        if (bent) {
          // Past the bend, along the seam's line before it.
          cv::Point2d before_bend = long_directions[kept];
          if (before_bend.dot(previous_direction) < 0) before_bend = -before_bend;
          previous_direction = before_bend;
          const cv::Point2d normal(-before_bend.y, before_bend.x);
          seam_normal = normal.dot(seam_normal) < 0 ? -normal : normal;
        }
        auto turned = bridgeAhead(trace_end, previous_direction);
        last_was_turn = !turned;
        if (!turned && !bent) turned = turnCorner(trace_end, previous_direction);
        // The bridge's or turn's crossings count against the end's max_steps too.
        if (!turned || steps_taken + static_cast<int>(turned->crossings.size()) > max_steps) break;
        previous = rounded(trace_end);
        const cv::Point turn_start = previous;
        auto nearEnds = [&](cv::Point q) {
          return std::max(std::abs(q.x - end.x), std::abs(q.y - end.y)) <= 2 * kExtendBesidePx ||
                 std::max(std::abs(q.x - turn_start.x), std::abs(q.y - turn_start.y)) <= 2 * kExtendBesidePx;
        };
        const size_t added_before_turn = added.size();
        bool blocked = false;
        int turn_on_seam = 0;
        for (const cv::Point2d& crossing : turned->crossings) {
          const cv::Point reached = rounded(crossing);
          // The turn runs along the seam or into the trace: a loop closed, or back onto it. A
          // few pixels of the seam's edge are passed (a hook of the edge into the corner).
          turn_on_seam = inSeam(seam_rows, reached) && !nearEnds(reached) ? turn_on_seam + 1 : 0;
          if (reached == previous) continue;
          if (turn_on_seam > kExtendMaxOnSeam ||
              std::find(added.begin(), added.begin() + static_cast<long>(added_before_turn), reached) !=
                  added.begin() + static_cast<long>(added_before_turn)) {
            blocked = true;
            break;
          }
          addLine(previous, reached);
          previous = reached;
        }
        if (blocked) break;
        turn_mark = added_before_turn;
        steps_taken += static_cast<int>(turned->crossings.size());
        recent.assign(turned->crossings.begin(), turned->crossings.end());
        current = recent.back();
        previous_direction = turned->direction;
        seam_normal = turned->normal;
      }
    }
  }
  return added;
}

// A line's end along a row: the column of the strongest rise out of the line (in
// `level_sign` * grey, so a dark line's end rises) within kLineEndSearchPx outward of
// `inside` (a column inside the line), to sub-pixel by a parabola through the gradients,
// and the rise across it (the mean 2-3 px out minus 2-3 px in). Empty off the image.
constexpr int kLineEndSearchPx = 8;
constexpr double kMinLineEndCosine = 0.7;  // the end's direction within 45 deg of the rows
struct LineEnd {
  double column = 0;
  double rise = 0;
};
std::optional<LineEnd> lineEndAlongRow(const cv::Mat& grey, int row, double inside, int outward, double level_sign) {
  const int start = static_cast<int>(std::lround(inside));
  const int first = std::min(start - 4 * outward, start + (kLineEndSearchPx + 4) * outward);
  const int last = std::max(start - 4 * outward, start + (kLineEndSearchPx + 4) * outward);
  if (row < 0 || row >= grey.rows || first < 0 || last >= grey.cols) return std::nullopt;
  auto value = [&](int j) {  // j px outward of `start`
    const int x = start + j * outward;
    return level_sign * (grey.depth() == CV_8U ? grey.at<std::uint8_t>(row, x) : grey.at<float>(row, x));
  };
  auto gradient = [&](int j) { return 0.5 * (value(j + 1) - value(j - 1)); };
  int best = -1;
  double best_gradient = 0;
  for (int j = 0; j <= kLineEndSearchPx; ++j) {
    if (const double g = gradient(j); g > best_gradient) {
      best_gradient = g;
      best = j;
    }
  }
  if (best < 0) return std::nullopt;
  const double before = gradient(best - 1), after = gradient(best + 1);
  const double denominator = before - 2 * best_gradient + after;
  const double offset = denominator < 0 ? std::clamp(0.5 * (before - after) / denominator, -0.5, 0.5) : 0.0;
  const double rise = 0.5 * (value(best + 2) + value(best + 3)) - 0.5 * (value(best - 2) + value(best - 3));
  return LineEnd{start + (best + offset) * outward, rise};
}

// Where Canny loses a step seam for a few rows beside a texture blob, the picked edge can
// run around the blob and come back (the stereo straight step: 8 px aside over 7 rows, 3-4
// mm off the seam). Such a detour is a stretch of at most kMaxDetourPx pixels whose ends are
// closer than 1/2.5 of its length, where the seam runs on in the chord's
// direction for kDetourApproachPx on both sides (within kMaxDetourTurnDeg): the seam is
// taken along the chord, where the grey image still has it. Returns whether any was.
constexpr int kMaxDetourPx = 40;
constexpr int kDetourRatioNumerator = 5, kDetourRatioDenominator = 2;  // length over chord: 2.5
constexpr int kDetourApproachPx = 10;
constexpr double kMaxDetourTurnDeg = 20.0;
bool straightenDetours(std::vector<OrderedPolyline>& ordered) {
  const double min_cosine = std::cos(kMaxDetourTurnDeg * M_PI / 180.0);
  auto unit = [](cv::Point from, cv::Point to) {
    const cv::Point2d d(to - from);
    const double length = std::hypot(d.x, d.y);
    return length > 0 ? d / length : cv::Point2d(0, 0);
  };
  bool any = false;
  for (auto& polyline : ordered) {
    if (polyline.closed) continue;
    const auto& pixels = polyline.pixels;
    const int n = static_cast<int>(pixels.size());
    std::vector<cv::Point> straightened;
    straightened.reserve(pixels.size());
    for (int i = 0; i < n; ++i) {
      straightened.push_back(pixels[static_cast<size_t>(i)]);
      if (i < kDetourApproachPx) continue;
      // The longest detour from i.
      int detour_end = -1;
      for (int j = std::min(n - 1 - kDetourApproachPx, i + kMaxDetourPx); j > i + 2; --j) {
        const cv::Point p = pixels[static_cast<size_t>(i)], q = pixels[static_cast<size_t>(j)];
        // The ratio first, in integers (most stretches are no detour).
        const int chord_squared = (q - p).dot(q - p), steps = j - i;
        if (chord_squared < 4 || kDetourRatioDenominator * kDetourRatioDenominator * steps * steps <
                                     kDetourRatioNumerator * kDetourRatioNumerator * chord_squared) {
          continue;
        }
        const cv::Point2d chord(q - p);
        const double chord_length = std::sqrt(static_cast<double>(chord_squared));
        const cv::Point2d before = unit(pixels[static_cast<size_t>(i - kDetourApproachPx)], p);
        const cv::Point2d after = unit(q, pixels[static_cast<size_t>(j + kDetourApproachPx)]);
        const cv::Point2d along = chord / chord_length;
        if (before.dot(after) >= min_cosine && before.dot(along) >= min_cosine && after.dot(along) >= min_cosine) {
          detour_end = j;
          break;
        }
      }
      if (detour_end < 0) continue;
      const std::vector<cv::Point> chord =
          rasterizeLine(pixels[static_cast<size_t>(i)], pixels[static_cast<size_t>(detour_end)]);
      straightened.insert(straightened.end(), chord.begin() + 1, chord.end() - 1);
      i = detour_end - 1;  // the loop appends the detour's end next
      any = true;
    }
    polyline.pixels = std::move(straightened);
  }
  return any;
}

// How alike the plate looks beside a candidate's matches in the two views: the normalized
// correlation of the texture in two bands along the row, 3-8 px to each side of the seam
// (past the seam's own profile), 3 rows high, each band's mean removed, pooled over up to
// kSimilaritySamples matches. Edge offsets alone cannot tell the seam's copy from another
// edge that runs beside it (the plate's outline, parallel to a straight seam, matches on
// every row just as well); the plate's texture beside the two can (flat background beside
// an outline, unrelated texture beside a texture blob). Nothing when the reference's bands
// have no texture to compare (a flat plate) or too few matches lie inside both images.
constexpr int kSimilarityNearPx = 3;
constexpr int kSimilarityFarPx = 8;
constexpr int kSimilarityHalfRows = 1;
constexpr size_t kSimilaritySamples = 48;
constexpr size_t kSimilarityMinSamples = 8;
constexpr double kSimilarityMinTexture = 1.5;  // grey levels RMS in the reference's bands
constexpr double kMinSimilarityWeight = 0.05;  // a candidate's weight never falls to zero
constexpr int kSimilarityBandPixels = (kSimilarityFarPx - kSimilarityNearPx + 1) * (2 * kSimilarityHalfRows + 1);

// The pooled sums of sideTextureSimilarity over one match's two bands.
template <typename Pixel>
void addBandSums(const cv::Mat& reference_grey, const cv::Mat& other_grey, cv::Point ref, cv::Point other,
                 std::array<double, 3>& sums) {
  std::array<double, kSimilarityBandPixels> a{}, b{};
  for (const int side : {-1, 1}) {
    double mean_a = 0, mean_b = 0;
    size_t n = 0;
    for (int dy = -kSimilarityHalfRows; dy <= kSimilarityHalfRows; ++dy) {
      const Pixel* ref_row = reference_grey.ptr<Pixel>(ref.y + dy);
      const Pixel* other_row = other_grey.ptr<Pixel>(other.y + dy);
      for (int dx = kSimilarityNearPx; dx <= kSimilarityFarPx; ++dx, ++n) {
        a[n] = static_cast<double>(ref_row[ref.x + side * dx]);
        b[n] = static_cast<double>(other_row[other.x + side * dx]);
        mean_a += a[n];
        mean_b += b[n];
      }
    }
    mean_a /= kSimilarityBandPixels;
    mean_b /= kSimilarityBandPixels;
    for (size_t i = 0; i < a.size(); ++i) {
      const double da = a[i] - mean_a, db = b[i] - mean_b;
      sums[0] += da * db;
      sums[1] += da * da;
      sums[2] += db * db;
    }
  }
}

// `match(k)` gives the k-th of `count` matches (reference pixel, other-view pixel); up to
// kSimilaritySamples whose bands are inside the image, spread evenly, are compared.
template <typename MatchAt>
std::optional<double> sideTextureSimilarity(const cv::Mat& reference_grey, const cv::Mat& other_grey, size_t count,
                                            const MatchAt& match) {
  const cv::Rect bounds(0, 0, reference_grey.cols, reference_grey.rows);
  const cv::Rect span(-kSimilarityFarPx, -kSimilarityHalfRows, 2 * kSimilarityFarPx + 1, 2 * kSimilarityHalfRows + 1);
  // One match a slot of count / kSimilaritySamples, the first in it whose bands are inside.
  std::array<double, 3> sums{0, 0, 0};  // sum ab, aa, bb
  size_t used = 0;
  const size_t slots = std::min(count, kSimilaritySamples);
  for (size_t slot = 0; slot < slots; ++slot) {
    for (size_t k = slot * count / slots; k < (slot + 1) * count / slots; ++k) {
      const auto [ref, other] = match(k);
      if ((span + ref) != ((span + ref) & bounds) || (span + other) != ((span + other) & bounds)) continue;
      if (reference_grey.depth() == CV_8U) {
        addBandSums<uchar>(reference_grey, other_grey, ref, other, sums);
      } else {
        addBandSums<float>(reference_grey, other_grey, ref, other, sums);
      }
      ++used;
      break;
    }
  }
  if (used < kSimilarityMinSamples) return std::nullopt;
  const double reference_rms = std::sqrt(sums[1] / static_cast<double>(2 * used * kSimilarityBandPixels));
  if (reference_rms < kSimilarityMinTexture) return std::nullopt;
  if (sums[2] <= 0) return 0.0;
  return sums[0] / std::sqrt(sums[1] * sums[2]);
}

// A fitted point whose offset jumps from its neighbours' along the seam by more than a
// surface allows (kMaxOffsetJumpPx, plus kUnobservedOffsetGradient per px between them),
// while they agree with each other, or an open seam's end point that jumps from the two
// before it: a one-sided fit at a seam's end extrapolated a trend (a T-junction's bar end
// 2.6 px off its neighbour, 5.8 mm). Such a point is dropped; returns how many were.
size_t dropOffsetSpikes(std::vector<MatchedPoint>& points, bool closed) {
  auto allowed = [](const MatchedPoint& a, const MatchedPoint& b) {
    return kMaxOffsetJumpPx + kUnobservedOffsetGradient * cv::norm(a.reference - b.reference);
  };
  auto jumps = [&](const MatchedPoint& a, const MatchedPoint& b) {
    return std::abs(a.offset - b.offset) > allowed(a, b);
  };
  const size_t n = points.size();
  if (n < 3) return 0;
  std::vector<unsigned char> spike(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const bool at_start = i == 0, at_end = i + 1 == n;
    if (!closed && (at_start || at_end)) {
      const MatchedPoint& next = points[at_start ? 1 : n - 2];
      const MatchedPoint& after = points[at_start ? 2 : n - 3];
      spike[i] = jumps(points[i], next) && !jumps(next, after) ? 1 : 0;
      continue;
    }
    const MatchedPoint& before = points[(i + n - 1) % n];
    const MatchedPoint& after = points[(i + 1) % n];
    spike[i] = jumps(points[i], before) && jumps(points[i], after) && !jumps(before, after) ? 1 : 0;
  }
  size_t kept = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!spike[i]) points[kept++] = points[i];
  }
  points.resize(kept);
  return n - kept;
}

constexpr double kMinKeptShare = 0.1;  // of a polyline's pixels output, or it is dropped

}  // namespace

Result<SeamCorrespondence> correspondSeam(const ViewImages& images, const std::vector<cv::Point>& picked_pixels,
                                          const MatchGeometry& geometry, const CorrespondenceOptions& options) {
  if (options.max_seeds < 2 || options.max_seeds > 100) {
    return Status::error(detail::concat("max seeds = ", options.max_seeds, ": must be in 2..100"));
  }
  if (options.fit_half_window < 1 || options.fit_max_half_window < options.fit_half_window) {
    return Status::error(detail::concat("local fit half windows ", options.fit_half_window, "..",
                                        options.fit_max_half_window, ": need 1 <= shortest <= longest"));
  }
  if (picked_pixels.empty()) return Status::error("the seam has no pixels");
  for (const cv::Mat* image :
       {&images.reference_grey, &images.other_grey, &images.reference_edges, &images.other_edges}) {
    if (image->empty()) return Status::error("an input image is empty");
    if (image->size() != images.reference_grey.size()) {
      return Status::error(detail::concat("image sizes differ: ", image->cols, "x", image->rows, " vs ",
                                          images.reference_grey.cols, "x", images.reference_grey.rows));
    }
  }
  if (images.reference_edges.type() != CV_8UC1 || images.other_edges.type() != CV_8UC1) {
    return Status::error("edge images must be 8-bit, one channel");
  }
  const cv::Rect bounds(0, 0, images.reference_grey.cols, images.reference_grey.rows);
  for (const auto& p : picked_pixels) {
    if (!bounds.contains(p)) return Status::error(detail::concat("seam pixel (", p.x, ", ", p.y, ") is off the image"));
  }

  SeamCorrespondence result;
  const SeamProfile profile = options.profile == SeamProfile::kAuto
                                  ? classifySeamProfile(images.reference_grey, picked_pixels, options.subpixel)
                                  : options.profile;
  std::vector<OrderedPolyline> ordered = orderSeam(picked_pixels, options.order);
  RowColumns seam_rows = indexPixels(picked_pixels);
  std::vector<cv::Point> seam_pixels = picked_pixels;
  // Only step seams: a dark line's thresholded skeleton already runs to the line's ends
  // (followed further, it ran on into the dark texture past them).
  if (options.follow_ends_px > 0 && profile == SeamProfile::kStep) {
    const std::vector<cv::Point> extension =
        followSeamEnds(images.reference_grey, ordered, seam_rows, profile, options.subpixel, options.follow_ends_px);
    if (!extension.empty()) {
      seam_pixels.insert(seam_pixels.end(), extension.begin(), extension.end());
      sortUnique(seam_pixels);
      ordered = orderSeam(seam_pixels, options.order);
      seam_rows = indexPixels(seam_pixels);
    }
  }
  result.followed_pixels = static_cast<int>(seam_pixels.size() - picked_pixels.size());
  // The seam's pixels are then the ordered ones (a detour's, and spurs the ordering pruned, gone).
  if (straightenDetours(ordered)) {
    seam_pixels.clear();
    for (const auto& polyline : ordered) {
      seam_pixels.insert(seam_pixels.end(), polyline.pixels.begin(), polyline.pixels.end());
    }
    sortUnique(seam_pixels);
    seam_rows = indexPixels(seam_pixels);
  }
  cv::Point2d centroid(0, 0);
  int min_x = bounds.width, max_x = 0;
  for (const auto& p : seam_pixels) {
    centroid += cv::Point2d(p);
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
  }
  centroid /= static_cast<double>(seam_pixels.size());

  // Candidate roles and their offset ranges (with a margin for the spread of the seam).
  const std::vector<ViewRole> roles = candidateRoles(geometry, options.reference_role);
  double global_low = std::numeric_limits<double>::infinity(), global_high = -global_low;
  std::vector<std::pair<double, double>> ranges;
  for (ViewRole role : roles) {
    auto range = geometry.offsetRange(role, centroid);
    range.first -= 3;
    range.second += 3;
    ranges.push_back(range);
    global_low = std::min(global_low, range.first);
    global_high = std::max(global_high, range.second);
  }
  if (!std::isfinite(global_low) || !std::isfinite(global_high)) return Status::error("the rig gives no offset range");

  // Other-view edges in the band the seam can map to.
  const int row_margin = 3;
  const RowColumns other_edges = indexEdges(
      images.other_edges, seam_rows.first_row - row_margin, seam_rows.first_row + seam_rows.rowCount() - 1 + row_margin,
      static_cast<int>(std::floor(min_x + global_low)), static_cast<int>(std::ceil(max_x + global_high)),
      geometry.sharedImage() ? &seam_rows : nullptr);

  // 1. Histogram of offsets (seed 000 §2.2).
  const int base = static_cast<int>(std::floor(global_low));
  std::vector<int> counts(static_cast<size_t>(std::ceil(global_high) - base + 1), 0);
  auto inSomeRange = [&](double offset) {
    for (const auto& range : ranges) {
      if (offset >= range.first && offset <= range.second) return true;
    }
    return false;
  };
  std::vector<cv::Point> ordered_pixels;
  for (const auto& polyline : ordered)
    ordered_pixels.insert(ordered_pixels.end(), polyline.pixels.begin(), polyline.pixels.end());
  for (const auto& p : ordered_pixels) {
    const auto row = other_edges.row(p.y);
    auto it = std::lower_bound(row.begin(), row.end(), static_cast<int>(std::floor(p.x + global_low)));
    for (; it != row.end() && *it <= p.x + global_high; ++it) {
      const double offset = *it - p.x;
      if (inSomeRange(offset)) ++counts[static_cast<size_t>(*it - p.x - base)];
    }
  }
  // Candidate peaks: local maxima of the 3-bin smoothed histogram, strongest first. The
  // strongest is the seed's choice; clutter in the edge image (texture, plate borders) can
  // outvote a seam whose disparity varies along it, so the best few peaks are each
  // propagated and the one whose edge covers most of the seam's rows wins.
  std::vector<int> smoothed(counts.size(), 0);
  for (size_t i = 0; i < counts.size(); ++i) {
    smoothed[i] = counts[i] + (i > 0 ? counts[i - 1] : 0) + (i + 1 < counts.size() ? counts[i + 1] : 0);
  }
  std::vector<int> peaks;
  for (size_t i = 0; i < smoothed.size(); ++i) {
    if (smoothed[i] == 0) continue;
    const bool left_ok = i == 0 || smoothed[i] >= smoothed[i - 1];
    const bool right_ok = i + 1 == smoothed.size() || smoothed[i] > smoothed[i + 1];
    if (left_ok && right_ok) peaks.push_back(static_cast<int>(i));
  }
  std::sort(peaks.begin(), peaks.end(),
            [&](int a, int b) { return smoothed[static_cast<size_t>(a)] > smoothed[static_cast<size_t>(b)]; });
  std::vector<int> distinct_peaks;
  for (int peak : peaks) {
    bool near_other = false;
    for (int chosen : distinct_peaks) near_other = near_other || std::abs(chosen - peak) < 5;
    if (!near_other) distinct_peaks.push_back(peak);
    if (distinct_peaks.size() == 8) break;
  }
  if (distinct_peaks.empty()) {
    return Status::error("no edge in the other view within the rig's disparity range: no correspondence found");
  }

  // Propagation window.
  const int window_x0 = std::max(0, static_cast<int>(std::floor(min_x + global_low)) - 2);
  const int window_x1 = std::min(bounds.width - 1, static_cast<int>(std::ceil(max_x + global_high)) + 2);
  const int window_y0 = std::max(0, other_edges.first_row);
  const int window_y1 = std::min(bounds.height - 1, other_edges.first_row + other_edges.rowCount() - 1);
  if (window_x1 < window_x0 || window_y1 < window_y0) return Status::error("the offset range leaves the image");
  // The indexed edges as a grid over the window, one byte a pixel: 0 off the edges, else
  // 1 + the stamp of the candidate that last reached it (constant-time lookups while
  // propagating, no clearing between candidates). The grid has a one-pixel border, so the
  // eight neighbours of a window pixel are always inside it.
  const int grid_width = window_x1 - window_x0 + 3;
  const size_t grid_pixels = static_cast<size_t>(grid_width) * static_cast<size_t>(window_y1 - window_y0 + 3);
  ScratchGrid grid(grid_pixels);
  grid.reserve(other_edges.values.size());
  auto grid_index = [&](int x, int y) {
    return static_cast<size_t>(y - window_y0 + 1) * static_cast<size_t>(grid_width) +
           static_cast<size_t>(x - window_x0 + 1);
  };
  for (int y = window_y0; y <= window_y1; ++y) {
    for (int x : other_edges.row(y)) {
      if (x >= window_x0 && x <= window_x1) grid.set(grid_index(x, y), 1);
    }
  }
  // The eight neighbours in the order the propagation visits them (rows, then columns).
  struct Neighbour {
    int dx, dy;
    long step;  // in the grid
  };
  std::array<Neighbour, 8> neighbours{};
  {
    size_t k = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx != 0 || dy != 0) neighbours[k++] = {dx, dy, static_cast<long>(dy) * grid_width + dx};
  }
  uchar stamp = 0;

  struct Candidate {
    double offset = 0;
    int seed_count = 0;
    std::vector<std::pair<cv::Point, double>> reached;  // other-view pixel and its offset
    int covered_rows = 0;
  };
  auto propagate = [&](double peak_offset) {
    Candidate candidate;
    candidate.offset = peak_offset;
    // 2. Seeds: pairs at the peak offset, spread along the seam.
    std::vector<std::pair<cv::Point, cv::Point>> pairs;
    // The other view's edges at the peak offset +-1 px, looked up in the grid (it holds
    // every indexed edge; the seam's rows are inside it).
    const auto peak = static_cast<int>(peak_offset);
    for (const auto& p : ordered_pixels) {
      for (int x = std::max(p.x + peak - 1, window_x0); x <= std::min(p.x + peak + 1, window_x1); ++x) {
        if (grid[grid_index(x, p.y)] != 0) pairs.push_back({p, {x, p.y}});
      }
    }
    if (pairs.empty()) return candidate;
    const size_t seed_count = std::min<size_t>(static_cast<size_t>(options.max_seeds), pairs.size());
    ++stamp;  // at most 8 candidates: never wraps
    const uchar reached_mark = static_cast<uchar>(stamp + 1);
    auto& queue = candidate.reached;
    // Per reached pixel, how far its offset may have drifted unobserved: along a run of the
    // other view's edge on one row the seam's row crossing is ambiguous and the offset is
    // only carried along, while the plate's disparity gradient goes on changing it (a
    // tilted square's far side, 5 px off its near side's offset after the top side).
    std::vector<float> slack;
    auto enqueue = [&](cv::Point pixel, double offset, float unobserved) {
      queue.push_back({pixel, offset});
      slack.push_back(unobserved);
    };
    for (size_t k = 0; k < seed_count; ++k) {
      const auto& [ref, other] = pairs[k * pairs.size() / seed_count];
      if (other.x < window_x0 || other.x > window_x1) continue;
      const size_t at = grid_index(other.x, other.y);
      if (grid[at] == reached_mark) continue;
      grid.set(at, reached_mark);
      enqueue(other, static_cast<double>(other.x - ref.x), 0.0F);
    }
    candidate.seed_count = static_cast<int>(queue.size());
    // 3. Propagation along the other view's connected edge, the offset kept continuous.
    const size_t max_propagated = 6 * seam_pixels.size() + 100;
    auto spread = [&](size_t head) {
      for (; head < queue.size() && queue.size() < max_propagated; ++head) {
        const auto [pixel, offset] = queue[head];
        const float unobserved = slack[head];
        const size_t centre = grid_index(pixel.x, pixel.y);
        for (const Neighbour& neighbour : neighbours) {
          const auto at = static_cast<size_t>(static_cast<long>(centre) + neighbour.step);
          const uchar cell = grid[at];
          if (cell == 0 || cell == reached_mark) continue;
          const int x = pixel.x + neighbour.dx, y = pixel.y + neighbour.dy;
          const auto ref_row = seam_rows.row(y);
          if (ref_row.empty()) continue;
          const int ref_x = nearestColumn(ref_row, x - offset);
          const double new_offset = x - ref_x;
          if (std::abs(new_offset - offset) > options.propagation_step_px + 1.0 + unobserved) continue;
          grid.change(at, reached_mark);
          enqueue({x, y}, new_offset,
                  neighbour.dy == 0 ? std::min(unobserved + kUnobservedOffsetGradient, kMaxUnobservedOffsetPx) : 0.0F);
        }
      }
    };
    spread(0);
    // Across the other copy's gaps (Canny breaks a step where the texture weakens it): a seam
    // row the propagation missed, within kMaxGapRows of a reached one, is seeded again with
    // the other-view edge pixels at that row's offset (+- the propagation step), and the
    // propagation goes on from them. Sweeps down and up the rows until one adds nothing.
    const auto seam_row_count = static_cast<long>(seam_rows.rowCount());
    std::vector<double> row_offset(static_cast<size_t>(seam_row_count), std::numeric_limits<double>::quiet_NaN());
    auto note_rows = [&](size_t from) {
      for (size_t k = from; k < queue.size(); ++k) {
        const long index = queue[k].first.y - seam_rows.first_row;
        if (index >= 0 && index < seam_row_count) row_offset[static_cast<size_t>(index)] = queue[k].second;
      }
    };
    note_rows(0);
    const int reach = static_cast<int>(options.propagation_step_px + 1.0);
    for (int sweep = 0; sweep < 4 && queue.size() < max_propagated; ++sweep) {
      bool grew = false;
      for (const long direction : {1L, -1L}) {
        long last_reached = std::numeric_limits<long>::min() / 2;
        for (long i = direction > 0 ? 0 : seam_row_count - 1; i >= 0 && i < seam_row_count; i += direction) {
          if (!std::isnan(row_offset[static_cast<size_t>(i)])) {
            last_reached = i;
            continue;
          }
          if (std::abs(i - last_reached) > static_cast<long>(kMaxGapRows)) continue;
          const double offset = row_offset[static_cast<size_t>(last_reached)];
          const int y = seam_rows.first_row + static_cast<int>(i);
          if (y < window_y0 || y > window_y1) continue;
          const size_t before = queue.size();
          for (const int ref_x : seam_rows.row(y)) {
            const int centre_x = static_cast<int>(std::lround(ref_x + offset));
            for (int x = std::max(centre_x - reach, window_x0); x <= std::min(centre_x + reach, window_x1); ++x) {
              const size_t at = grid_index(x, y);
              if (grid[at] == 0 || grid[at] == reached_mark) continue;
              grid.change(at, reached_mark);
              enqueue({x, y}, static_cast<double>(x - ref_x), 0.0F);
            }
          }
          if (queue.size() == before) continue;
          spread(before);
          note_rows(before);
          grew = true;
          if (!std::isnan(row_offset[static_cast<size_t>(i)])) last_reached = i;
        }
      }
      if (!grew) break;
    }
    candidate.covered_rows =
        static_cast<int>(std::count_if(row_offset.begin(), row_offset.end(), [](double o) { return !std::isnan(o); }));
    return candidate;
  };

  // The seam's copy covers its rows with about as many pixels as the seam has; a leak
  // into clutter (texture, plate borders) reaches many more.
  auto coverage_score = [&](const Candidate& c) {
    if (c.reached.empty()) return 0.0;
    const double a = static_cast<double>(c.reached.size()), b = static_cast<double>(seam_pixels.size());
    return c.covered_rows * std::min(a, b) / std::max(a, b);
  };
  std::vector<Candidate> candidates;
  double best_coverage = 0;
  for (int peak : distinct_peaks) {
    candidates.push_back(propagate(base + peak));
    best_coverage = std::max(best_coverage, coverage_score(candidates.back()));
  }
  if (best_coverage <= 0) return Status::error("no seed found at the histogram's peaks: no correspondence found");

  const double min_sine = std::sin(options.min_scanline_angle_deg * M_PI / 180.0);
  const double min_shallow_sine = std::sin(options.min_shallow_angle_deg * M_PI / 180.0);
  const double psvs_min_shallow_sine =
      std::sin(std::max(options.min_shallow_angle_deg, kPsvsMinShallowAngleDeg) * M_PI / 180.0);

  // Reference positions, refined once: across the seam along the scanline where the seam
  // is steep, vertically where it runs along the scanline.
  std::vector<std::vector<ReferenceSample>> reference(ordered.size());
  for (size_t k = 0; k < ordered.size(); ++k) {
    const auto& polyline = ordered[k];
    reference[k].resize(polyline.pixels.size());
    for (size_t i = 0; i < polyline.pixels.size(); ++i) {
      const cv::Point p = polyline.pixels[i];
      ReferenceSample& sample = reference[k][i];
      sample.position = cv::Point2d(p);
      const cv::Point2d tangent = tangentAt(polyline.pixels, i, polyline.closed);
      sample.normal = {-tangent.y, tangent.x};
      sample.steep = std::abs(tangent.y) >= min_sine;
      double line_strength = 0;  // no line feature found here
      if (sample.steep) {
        if (auto u = refineTwice(images.reference_grey, true, p.y, p.x, profile, options.subpixel)) {
          sample.position.x = u->position;
          sample.refined = true;
          line_strength = u->strength;
        }
      } else if (auto v = refineTwice(images.reference_grey, false, p.x, p.y, profile, options.subpixel)) {
        sample.position.y = v->position;
        sample.row_refined = true;
        line_strength = v->strength;
      }
      if (profile == SeamProfile::kStep) {
        sample.near_level = bandLevel(images.reference_grey, sample.position, -sample.normal);
        sample.far_level = bandLevel(images.reference_grey, sample.position, sample.normal);
        sample.band_contrast = sample.far_level - sample.near_level;
      }
      sample.contrast = profile == SeamProfile::kStep
                            ? crossContrast(images.reference_grey, sample.position, sample.normal, profile)
                            : line_strength;
    }
  }
  const auto seam_contrast = markOffSeamSamples(reference, !geometry.sharedImage());
  if (seam_contrast) remeasureLateralJumps(images.reference_grey, ordered, reference, *seam_contrast, profile);
  if (seam_contrast && profile == SeamProfile::kStep) trimWeakEnds(ordered, seam_rows, reference, *seam_contrast);
  // Where the seam runs near the scanlines its match is the row error over the slope: the
  // reference rows are smoothed by the same local curve the other view's copy is fitted with.
  {
    std::vector<cv::Point2d> rows;
    for (size_t k = 0; k < ordered.size(); ++k) {
      const long n = static_cast<long>(reference[k].size());
      std::vector<double> smoothed_rows(static_cast<size_t>(n), std::numeric_limits<double>::quiet_NaN());
      for (long i = 0; i < n; ++i) {
        const ReferenceSample& sample = reference[k][static_cast<size_t>(i)];
        if (sample.steep || !sample.row_refined || !sample.on_seam) continue;
        rows.clear();
        int before = 0, after = 0;
        for (long j = i - options.shallow_half_span; j <= i + options.shallow_half_span; ++j) {
          long index = j;
          if (ordered[k].closed) index = ((j % n) + n) % n;
          if (index < 0 || index >= n) continue;
          const ReferenceSample& neighbour = reference[k][static_cast<size_t>(index)];
          if (!neighbour.steep && neighbour.row_refined && neighbour.on_seam) {
            rows.push_back(neighbour.position);
            before += j < i ? 1 : 0;
            after += j > i ? 1 : 0;
          }
        }
        // Near the seam's end (or a corner into a steep part) the curve is one-sided: the
        // sample keeps its own row and is not measured along the columns.
        if (std::min(before, after) < options.shallow_half_span / 2) continue;
        if (const auto curve =
                fitRowCurve(rows, sample.position.x, static_cast<size_t>(options.shallow_half_span + 1))) {
          smoothed_rows[static_cast<size_t>(i)] = curve->at(sample.position.x);
        }
      }
      for (long i = 0; i < n; ++i) {
        if (std::isfinite(smoothed_rows[static_cast<size_t>(i)])) {
          reference[k][static_cast<size_t>(i)].position.y = smoothed_rows[static_cast<size_t>(i)];
          reference[k][static_cast<size_t>(i)].row_smoothed = true;
        }
      }
    }
  }

  // 4. Sub-pixel measurement in the other view for one candidate; the candidate whose
  // copy gives the most consistent row matches wins (a wrong seed offset re-attributes
  // the copy's crossings and loses whole sides of the seam).
  struct Measurement {
    std::vector<std::vector<MatchedPoint>> points;
    std::vector<std::vector<bool>> measured;
    std::vector<std::vector<bool>> shallow;  // measured along the columns (matchShallowCrossing)
    size_t measured_total = 0;
    ViewRole role = ViewRole::kLeft;
  };
  // Returns nothing when the candidate cannot measure more than `to_beat` points (when there
  // is one to beat): an upper bound (every shallow sample, and every steep one whose row has
  // a reached pixel passing the consistency test below) is counted before any sub-pixel work.
  // The view the candidate's offset makes the reference: the first role whose range holds it.
  auto roleOf = [&](const Candidate& candidate) {
    for (size_t r = 0; r < roles.size(); ++r) {
      if (candidate.offset >= ranges[r].first && candidate.offset <= ranges[r].second) return roles[r];
    }
    return roles.front();
  };
  auto measure = [&](const Candidate& candidate, std::optional<size_t> to_beat) -> std::optional<Measurement> {
    Measurement m;
    m.role = roleOf(candidate);
    // The reached pixels grouped by row (one flat array, rows by their start offsets).
    const auto row_count = static_cast<size_t>(other_edges.rowCount());
    std::vector<int> row_start(row_count + 1, 0);
    for (const auto& reached : candidate.reached) {
      const int index = reached.first.y - other_edges.first_row;
      if (index >= 0 && index < static_cast<int>(row_count)) ++row_start[static_cast<size_t>(index) + 1];
    }
    std::partial_sum(row_start.begin(), row_start.end(), row_start.begin());
    std::vector<PropagatedPixel> propagated(static_cast<size_t>(row_start.back()));
    {
      std::vector<int> fill(row_start.begin(), row_start.end() - 1);
      for (const auto& [pixel, offset] : candidate.reached) {
        const int index = pixel.y - other_edges.first_row;
        if (index >= 0 && index < static_cast<int>(row_count)) {
          propagated[static_cast<size_t>(fill[static_cast<size_t>(index)]++)] = {pixel.x, offset};
        }
      }
    }
    size_t bound = 0;
    for (size_t k = 0; to_beat && k < ordered.size() && bound <= *to_beat; ++k) {
      for (size_t i = 0; i < ordered[k].pixels.size(); ++i) {
        const ReferenceSample& sample = reference[k][i];
        if (!sample.on_seam) continue;
        if (!sample.steep) {
          bound += sample.row_smoothed && std::abs(sample.normal.x) >= min_shallow_sine ? 1 : 0;
          continue;
        }
        if (!sample.refined) continue;
        const int index = ordered[k].pixels[i].y - other_edges.first_row;
        if (index < 0 || index >= static_cast<int>(row_count)) continue;
        for (int j = row_start[static_cast<size_t>(index)]; j < row_start[static_cast<size_t>(index) + 1]; ++j) {
          const PropagatedPixel& other = propagated[static_cast<size_t>(j)];
          if (std::abs(other.x - sample.position.x - other.offset) <= kMaxCrossingInconsistencyPx) {
            ++bound;
            break;
          }
        }
      }
    }
    if (to_beat && bound <= *to_beat) return std::nullopt;
    for (size_t k = 0; k < ordered.size(); ++k) {
      const size_t n = ordered[k].pixels.size();
      std::vector<MatchedPoint> points(n);
      std::vector<bool> measured(n, false), shallow(n, false);
      // The offsets of the last few measurements along the seam: their median steers a
      // shallow sample's choice between crossings, so one stray measurement does not pull
      // the next ones off.
      std::array<double, 5> recent_offsets{};
      size_t recent_count = 0;
      // Each steep crossing's other-view pixel: the polyline's most consistent track through
      // the propagated pixels on their rows whose offsets are consistent with their own
      // propagated offsets (-1: none).
      std::vector<int> track_choice(n, -1);
      // The track's offsets to the pixel level, seam positions ascending: after more than
      // kStaleOffsetSamples without a measurement a shallow sample expects the offset
      // interpolated between the nearest of them on each side, not the recent offsets, which
      // go stale along a side that nothing measures (a tilted plate's far side was 5 px off).
      std::vector<std::pair<size_t, double>> steep_preview;
      {
        std::vector<TrackOption> track_options;
        for (size_t i = 0; i < n; ++i) {
          const ReferenceSample& sample = reference[k][i];
          if (!sample.on_seam || !sample.steep || !sample.refined) continue;
          const int index = ordered[k].pixels[i].y - other_edges.first_row;
          if (index < 0 || index >= static_cast<int>(row_count)) continue;
          for (int j = row_start[static_cast<size_t>(index)]; j < row_start[static_cast<size_t>(index) + 1]; ++j) {
            const PropagatedPixel& other = propagated[static_cast<size_t>(j)];
            const double offset = other.x - sample.position.x;
            const double consistency = std::abs(offset - other.offset);
            if (consistency <= kMaxCrossingInconsistencyPx) track_options.push_back({i, other.x, offset, consistency});
          }
        }
        const auto chosen_options = chooseTrack(track_options);
        for (size_t o = 0; o < track_options.size(); ++o) {
          if (!chosen_options[o]) continue;
          track_choice[track_options[o].sample] = track_options[o].x;
          steep_preview.emplace_back(track_options[o].sample, track_options[o].offset);
        }
      }
      auto previewBetween = [&](size_t i) {
        const auto after = std::lower_bound(steep_preview.begin(), steep_preview.end(), std::make_pair(i, -1e300));
        const bool closed = ordered[k].closed;
        if (steep_preview.empty() || (!closed && (after == steep_preview.begin() || after == steep_preview.end()))) {
          return std::numeric_limits<double>::quiet_NaN();
        }
        const auto& next = after != steep_preview.end() ? *after : steep_preview.front();
        const auto& prev = after != steep_preview.begin() ? *(after - 1) : steep_preview.back();
        const auto to_next = static_cast<double>((next.first + n - i) % n);
        const auto from_prev = static_cast<double>((i + n - prev.first) % n);
        if (to_next + from_prev <= 0 || to_next + from_prev >= static_cast<double>(n)) {
          return std::numeric_limits<double>::quiet_NaN();
        }
        return (prev.second * to_next + next.second * from_prev) / (to_next + from_prev);
      };
      // In a complex image a column profile carries the other view's texture, and a shallow
      // sample's offset error is the row's error over the slope: the arc's end, 5-10 deg
      // from the scanlines, was measured 2 px off and extrapolated 14 mm. Where the polyline
      // has steep matches, the fit takes its offset from them there; where it has none (a
      // T-junction's bar) the shallow samples are all there is.
      const double shallow_sine =
          geometry.sharedImage() && !steep_preview.empty() ? psvs_min_shallow_sine : min_shallow_sine;
      std::optional<size_t> last_measured;
      for (size_t i = 0; i < n; ++i) {
        const ReferenceSample& sample = reference[k][i];
        MatchedPoint& point = points[i];
        point.reference = sample.position;
        point.measured_offset = std::numeric_limits<double>::quiet_NaN();
        point.interpolated = true;
        if (!sample.on_seam) continue;
        if (!sample.steep) {
          if (!sample.row_smoothed || std::abs(sample.normal.x) < shallow_sine) continue;
          // The median of the recent offsets along the seam.
          double previous_offset = std::numeric_limits<double>::quiet_NaN();
          if (recent_count > 0) {
            std::array<double, 5> sorted = recent_offsets;
            const size_t used = std::min(recent_count, sorted.size());
            std::nth_element(sorted.begin(), sorted.begin() + used / 2, sorted.begin() + used);
            previous_offset = sorted[used / 2];
          }
          if (!last_measured || i - *last_measured > kStaleOffsetSamples) {
            if (const double between = previewBetween(i); std::isfinite(between)) previous_offset = between;
          }
          const cv::Point2d tangent(sample.normal.y, -sample.normal.x);
          const auto other = matchShallowCrossing(images.other_grey, geometry, m.role, sample.position, tangent,
                                                  std::isfinite(previous_offset) ? previous_offset : candidate.offset,
                                                  profile, options.subpixel, options.shallow_half_span,
                                                  std::tan(options.min_shallow_angle_deg * M_PI / 180.0));
          if (!other) continue;
          const double offset = other->x - sample.position.x;
          // The crossing must be this seam's copy: near the recent offsets when there are
          // some, else inside the rig's range.
          if (std::isfinite(previous_offset) ? std::abs(offset - previous_offset) > 4.0
                                             : std::abs(offset - candidate.offset) > 2.0 * options.shallow_half_span) {
            continue;
          }
          point.measured_offset = offset;
          point.other = *other;
          point.interpolated = false;
          measured[i] = true;
          shallow[i] = true;
          recent_offsets[recent_count++ % recent_offsets.size()] = point.measured_offset;
          last_measured = i;
          ++m.measured_total;
          continue;
        }
        // The other-view pixel the polyline's track chose for this crossing (chooseTrack).
        if (track_choice[i] < 0) continue;
        const int best_x = track_choice[i];
        double other_row = geometry.otherRow(m.role, sample.position, best_x);
        auto u_other = refineAtRow(images.other_grey, other_row, best_x, profile, options.subpixel);
        if (u_other) {
          // The other view's row depends on the match when the PSVS has refraction terms:
          // measure again on the corrected row (nothing to redo when it did not move).
          const double corrected_row = geometry.otherRow(m.role, sample.position, *u_other);
          if (std::abs(corrected_row - other_row) > 1e-3) {
            other_row = corrected_row;
            u_other = refineAtRow(images.other_grey, other_row, *u_other, profile, options.subpixel);
          }
        }
        if (!u_other || std::abs(*u_other - best_x) > 3.0) continue;
        point.measured_offset = *u_other - sample.position.x;
        point.other = {*u_other, other_row};
        point.interpolated = false;
        measured[i] = true;
        recent_offsets[recent_count++ % recent_offsets.size()] = point.measured_offset;
        last_measured = i;
        ++m.measured_total;
      }
      m.points.push_back(std::move(points));
      m.measured.push_back(std::move(measured));
      m.shallow.push_back(std::move(shallow));
    }
    return m;
  };
  // A candidate's score: its consistent row matches, weighed by how alike the plate looks
  // beside them in the two views (sideTextureSimilarity).
  auto similarity_weight = [&](const Candidate& candidate) {
    const ViewRole role = roleOf(candidate);
    const auto similarity =
        sideTextureSimilarity(images.reference_grey, images.other_grey, candidate.reached.size(), [&](size_t k) {
          const auto& [pixel, offset] = candidate.reached[k];
          const cv::Point ref(static_cast<int>(std::lround(pixel.x - offset)), pixel.y);
          const double other_row = geometry.otherRow(role, cv::Point2d(ref), pixel.x);
          return std::pair<cv::Point, cv::Point>(ref, {pixel.x, static_cast<int>(std::lround(other_row))});
        });
    return similarity ? std::optional<double>(std::max(*similarity, kMinSimilarityWeight)) : std::nullopt;
  };
  Measurement chosen;
  const Candidate* chosen_candidate = nullptr;
  double chosen_score = 0;
  // The contenders (coverage at least half the best's) with their weights, the likeliest
  // first: the first one measured then sets the score the others' upper bounds must beat.
  std::vector<std::pair<const Candidate*, double>> contenders;
  for (const auto& candidate : candidates) {
    if (coverage_score(candidate) >= 0.5 * best_coverage) contenders.emplace_back(&candidate, 1.0);
  }
  if (contenders.size() > 1) {  // a lone contender needs no weight
    // One that cannot be compared (its matches' bands off the image) is weighed as the
    // least alike of the others: neither preferred nor dropped for it. None comparable
    // (a flat plate): all weigh 1.
    std::vector<std::optional<double>> similarities;
    double least = 1.0;
    for (const auto& contender : contenders) {
      similarities.push_back(similarity_weight(*contender.first));
      if (similarities.back()) least = std::min(least, *similarities.back());
    }
    for (size_t c = 0; c < contenders.size(); ++c) contenders[c].second = similarities[c].value_or(least);
    std::stable_sort(contenders.begin(), contenders.end(), [&](const auto& a, const auto& b) {
      return a.second * coverage_score(*a.first) > b.second * coverage_score(*b.first);
    });
  }
  for (const auto& [candidate, weight] : contenders) {
    // The first measured candidate is kept even with nothing measured (then refused below);
    // a later one must be able to beat its score.
    auto m = chosen_candidate ? measure(*candidate, static_cast<size_t>(chosen_score / weight))
                              : measure(*candidate, std::nullopt);
    if (!m) continue;
    const double score = weight * static_cast<double>(m->measured_total);
    if (!chosen_candidate || score > chosen_score) {
      chosen = std::move(*m);
      chosen_candidate = candidate;
      chosen_score = score;
    }
  }
  result.seed_offset = chosen_candidate->offset;
  result.seed_count = chosen_candidate->seed_count;
  result.reference_role = chosen.role;
  const ViewRole role = chosen.role;
  for (const auto& [pixel, offset] : chosen_candidate->reached) result.other_pixels.push_back(pixel);
  const size_t measured_total = chosen.measured_total;

  // 4b. A line's free end beyond the reach of the fit's extrapolation (a polyline's last
  // segment within the unmeasured angle of the rows: no row crossing, and in a complex
  // image no column measurement beside steep matches) is a point feature of its own: the
  // line stops, and where it stops is measurable along the row in both views (session 13).
  // Its offset is taken as a measurement there when the other view's line ends within
  // kLineEndSearchPx outward of where the polyline's nearest measurement's offset puts it,
  // rising by half to twice as much, and that offset stays within what the surface allows
  // between them (kMaxOffsetJumpPx plus kUnobservedOffsetGradient per px) and within the
  // rig's range. The fit then interpolates up to it (its start gate grows with the gap,
  // offsetGateFloor). A polyline without any measurement (a T-junction's bar within the
  // rows' unmeasured angle) takes the prediction from the nearest measurement of the seam's
  // other polylines (the stem's, at the junction), so that its two ends are anchored and
  // the bar interpolated between them (session 15; it was dropped whole: the fresh PSVS
  // T-junction of texture 20, 45 % covered). The end is the last sample on the seam within
  // kLineEndInwardSamples of the polyline's end (a line's faint tail is off the seam).
  constexpr size_t kLineEndInwardSamples = 6;
  std::vector<std::vector<unsigned char>> line_end_anchor(ordered.size());
  for (size_t k = 0; k < ordered.size(); ++k) line_end_anchor[k].assign(ordered[k].pixels.size(), 0);
  if (profile == SeamProfile::kDarkLine || profile == SeamProfile::kBrightLine) {
    const double level_sign = profile == SeamProfile::kDarkLine ? 1.0 : -1.0;
    for (size_t k = 0; k < ordered.size(); ++k) {
      const auto& polyline = ordered[k];
      const size_t n = polyline.pixels.size();
      if (polyline.closed || n < 2 * kExtendFitPoints) continue;
      auto& points = chosen.points[k];
      auto& measured = chosen.measured[k];
      const bool measured_itself = std::find(measured.begin(), measured.end(), true) != measured.end();
      for (const bool at_back : {false, true}) {
        size_t end = at_back ? n - 1 : 0;
        for (size_t step = 0; step < kLineEndInwardSamples && !reference[k][end].on_seam; ++step) {
          end = at_back ? end - 1 : end + 1;
        }
        const ReferenceSample& sample = reference[k][end];
        if (measured[end] || !sample.on_seam) continue;
        // The nearest measurement along the polyline; without one, the nearest of the others.
        const MatchedPoint* nearest = nullptr;
        for (size_t step = 1; step < n && !nearest && measured_itself; ++step) {
          const size_t i = at_back ? n - 1 - step : step;
          if (measured[i]) nearest = &points[i];
        }
        double nearest_distance = std::numeric_limits<double>::infinity();
        for (size_t other = 0; other < ordered.size() && !measured_itself; ++other) {
          if (other == k) continue;
          for (size_t i = 0; i < chosen.points[other].size(); ++i) {
            const double distance = cv::norm(chosen.points[other][i].reference - points[end].reference);
            if (chosen.measured[other][i] && distance < nearest_distance) {
              nearest_distance = distance;
              nearest = &chosen.points[other][i];
            }
          }
        }
        if (!nearest) continue;
        const double distance = cv::norm(nearest->reference - points[end].reference);
        if (distance <= options.max_extrapolation_px) continue;
        const cv::Point end_pixel = polyline.pixels[at_back ? n - 1 : 0];
        const cv::Point2d back(at_back ? polyline.pixels[n - kExtendFitPoints] : polyline.pixels[kExtendFitPoints - 1]);
        cv::Point2d outward = cv::Point2d(end_pixel) - back;
        outward /= std::max(1e-9, cv::norm(outward));
        // Steeper ends are crossed by the rows (measured above), and a row must cross the end.
        if (std::abs(outward.x) < kMinLineEndCosine || !isFreeEnd(seam_rows, end_pixel, outward)) continue;
        // The search starts on the line: at the end sample's pixel, not past it in a tail.
        const int row = static_cast<int>(std::lround(sample.position.y));
        const int inside = polyline.pixels[end].x;
        const int sign = outward.x > 0 ? 1 : -1;
        const auto reference_end = lineEndAlongRow(images.reference_grey, row, inside, sign, level_sign);
        if (!reference_end || reference_end->rise <= 0) continue;
        const double predicted = nearest->measured_offset;
        const double other_inside = inside + predicted;
        const int other_row = static_cast<int>(std::lround(
            geometry.otherRow(role, cv::Point2d(reference_end->column, row), reference_end->column + predicted)));
        const auto other_end = lineEndAlongRow(images.other_grey, other_row, other_inside, sign, level_sign);
        if (!other_end || other_end->rise < 0.5 * reference_end->rise || other_end->rise > 2 * reference_end->rise) {
          continue;
        }
        const double offset = other_end->column - reference_end->column;
        if (std::abs(offset - predicted) > kMaxOffsetJumpPx + kUnobservedOffsetGradient * distance) continue;
        const auto [low, high] = geometry.offsetRange(role, points[end].reference);
        if (offset < low - 1 || offset > high + 1) continue;
        points[end].measured_offset = offset;
        points[end].interpolated = false;
        points[end].other = {points[end].reference.x + offset,
                             geometry.otherRow(role, points[end].reference, points[end].reference.x + offset)};
        measured[end] = true;
        line_end_anchor[k][end] = 1;
        chosen.shallow[k][end] = false;
        ++result.matched_line_ends;
      }
    }
  }

  // 5. Local fit of the offset along the seam.
  for (size_t k = 0; k < ordered.size(); ++k) {
    const auto& polyline = ordered[k];
    const size_t n = polyline.pixels.size();
    const std::vector<unsigned char>& anchored = line_end_anchor[k];
    const std::vector<MatchedPoint>& points = chosen.points[k];
    const std::vector<bool>& measured = chosen.measured[k];
    const std::vector<bool>& shallow = chosen.shallow[k];
    // In a PSVS complex image a column profile also carries the other view's texture, which
    // differs between the two copies, and the slope amplifies it: the shallow measurements
    // of the square's near-horizontal sides scatter by +-0.6 px where a plane through the
    // steep sides is exact. There they only fill what the steep ones leave uncovered; with
    // two cameras both views see the same texture and they are measurements like the others.
    const bool shallow_as_fallback = geometry.sharedImage();
    std::vector<size_t> all_index, primary_index;
    for (size_t i = 0; i < n; ++i) {
      if (!measured[i]) continue;
      all_index.push_back(i);
      if (!(shallow_as_fallback && shallow[i])) primary_index.push_back(i);
    }
    std::vector<MatchedPoint> kept;
    kept.reserve(n);
    if (!all_index.empty()) {
      std::vector<cv::Point2d> positions;
      std::vector<double> offsets;
      std::vector<unsigned char> anchors;
      FitScratch fit_scratch;
      const long period = static_cast<long>(n);
      auto index_distance = [&](size_t a, size_t b) {
        long d = std::abs(static_cast<long>(a) - static_cast<long>(b));
        if (polyline.closed) d = std::min(d, period - d);
        return d;
      };
      // The measured points of an index in one array each (the window sums read them in order).
      struct MeasuredColumns {
        std::vector<size_t> index;  // seam positions, ascending
        std::vector<double> u, v, offset;
      };
      auto columnsOf = [&](const std::vector<size_t>& index) {
        MeasuredColumns columns{index, {}, {}, {}};
        for (size_t j : index) {
          columns.u.push_back(points[j].reference.x);
          columns.v.push_back(points[j].reference.y);
          columns.offset.push_back(points[j].measured_offset);
        }
        return columns;
      };
      const MeasuredColumns primary_columns = columnsOf(primary_index);
      const MeasuredColumns all_columns =
          primary_index.size() == all_index.size() ? MeasuredColumns{} : columnsOf(all_index);
      // The local fit at point i from the measured points of `index`, up to fit_half_window
      // on each side along the seam; empty when the nearest is too far.
      auto fitFrom = [&](size_t i, const MeasuredColumns& columns, long& nearest,
                         long half_window) -> std::optional<LocalFit> {
        const std::vector<size_t>& index = columns.index;
        nearest = std::numeric_limits<long>::max();
        if (index.empty()) return std::nullopt;
        const auto mid = std::lower_bound(index.begin(), index.end(), i);
        const long m = static_cast<long>(index.size());
        const long start = mid - index.begin();
        const long reach = std::min<long>(half_window, m);
        // The nearest measurement is one of the two around i (around a closed seam too).
        if (polyline.closed || start < m)
          nearest = std::min(nearest, index_distance(i, index[static_cast<size_t>(start % m)]));
        if (polyline.closed || start > 0) {
          nearest = std::min(nearest, index_distance(i, index[static_cast<size_t>((start - 1 + m) % m)]));
        }
        // Between two measurements the affine model interpolates (exact on a plane);
        // beyond the last one it may only extrapolate a short way.
        const bool has_before = polyline.closed || start > 0;
        const bool has_after = polyline.closed || start < m;
        const double allowed =
            (has_before && has_after) ? options.max_interpolation_gap_px : options.max_extrapolation_px;
        if (nearest > allowed) return std::nullopt;
        const cv::Point2d at = points[i].reference;
        // The window is the measured points [start - reach, start + reach) clipped to the
        // seam's ends, or taken around a closed seam: at most two runs of the arrays. A
        // closed seam with fewer than 2 reach + 1 measurements takes some twice (the
        // gathering below keeps that).
        if (!polyline.closed || 2 * reach < m) {
          const long lo = polyline.closed ? start - reach : std::max(0L, start - reach);
          const long hi = polyline.closed ? start + reach : std::min(m, start + reach);
          std::array<std::pair<long, long>, 2> runs{{{lo, hi}, {0, 0}}};
          if (lo < 0) runs = {{{lo + m, m}, {0, hi}}};
          if (hi > m) runs = {{{lo, m}, {0, hi - m}}};
          // Usually fitOffset keeps every point: then one pass of sums and one of residuals.
          WindowSums sums;
          for (const auto& [from, to] : runs) {
            for (long q = from; q < to; ++q) {
              const auto k = static_cast<size_t>(q);
              sums.add({columns.u[k] - at.x, columns.v[k] - at.y}, columns.offset[k]);
            }
          }
          if (sums.solveAllInliers()) {
            double largest_residual = 0, ssr = 0;
            for (const auto& [from, to] : runs) {
              for (long q = from; q < to; ++q) {
                const auto k = static_cast<size_t>(q);
                const double residual = columns.offset[k] - sums.predict({columns.u[k] - at.x, columns.v[k] - at.y});
                ssr += residual * residual;
                largest_residual = std::max(largest_residual, std::abs(residual));
              }
            }
            // fitOffset keeps every point when all residuals are within the gate's floor or
            // when its gate (a multiple of the median residual) reaches the largest one, which
            // a count tells (see medianAtLeast).
            bool keeps_all = largest_residual <= kMinResidualGatePx;
            if (!keeps_all) {
              const double threshold = largest_residual / kMadGateFactor * (1 + 1e-9);
              size_t below = 0, count = 0;
              for (const auto& [from, to] : runs) {
                for (long q = from; q < to; ++q, ++count) {
                  const auto k = static_cast<size_t>(q);
                  below +=
                      std::abs(columns.offset[k] - sums.predict({columns.u[k] - at.x, columns.v[k] - at.y})) < threshold
                          ? 1
                          : 0;
                }
              }
              keeps_all = below <= count / 2;
            }
            if (keeps_all) {
              const LocalFit fit = sums.finish(ssr);
              if (!fit.ok) return std::nullopt;
              return fit;
            }
          } else if (sums.decided()) {
            return std::nullopt;  // fitOffset fails the same way
          }
        }
        // Outliers possible: the robust fit on the gathered window.
        positions.clear();
        offsets.clear();
        anchors.clear();
        auto take = [&](long k) {
          const size_t j = index[static_cast<size_t>(((k % m) + m) % m)];
          positions.push_back(points[j].reference);
          offsets.push_back(points[j].measured_offset);
          anchors.push_back(anchored[j]);
        };
        for (long k = 0; k < reach; ++k) {
          const long forward = start + k, backward = start - 1 - k;
          if (polyline.closed || forward < m) take(forward);
          if ((polyline.closed && 2 * k + 1 < m) || (!polyline.closed && backward >= 0)) take(backward);
        }
        const LocalFit fit = fitOffset(positions, offsets, at, fit_scratch, &anchors);
        if (!fit.ok) return std::nullopt;
        return fit;
      };
      // The short window's fit at every seam point, then the outliers it leaves: a
      // measurement farther from its own short fit than the seam's robust spread of those
      // residuals (3 MADs, never below kMinResidualGatePx). The longer windows leave them out.
      std::vector<std::optional<LocalFit>> short_fits(n);
      std::vector<long> nearest_of(n, 0);
      std::vector<unsigned char> used_all_of(n, 0);
      for (size_t i = 0; i < n; ++i) {
        if (!reference[k][i].on_seam) continue;
        bool used_all = primary_index.size() == all_index.size();
        short_fits[i] = fitFrom(i, primary_columns, nearest_of[i], options.fit_half_window);
        if (!short_fits[i] && !used_all) {
          short_fits[i] = fitFrom(i, all_columns, nearest_of[i], options.fit_half_window);
          used_all = true;
        }
        used_all_of[i] = used_all ? 1 : 0;
      }
      auto prefixOf = [&](const MeasuredColumns& columns) {
        std::vector<double> residuals;
        residuals.reserve(columns.index.size());
        for (size_t q = 0; q < columns.index.size(); ++q) {
          const auto& fit = short_fits[columns.index[q]];
          residuals.push_back(fit ? std::abs(columns.offset[q] - fit->offset)
                                  : std::numeric_limits<double>::infinity());
        }
        std::vector<double> work = residuals;
        const double gate = work.empty() ? 0.0 : std::max(kMinResidualGatePx, kMadGateFactor * medianOf(work));
        std::vector<unsigned char> inlier(residuals.size());
        for (size_t q = 0; q < residuals.size(); ++q) inlier[q] = residuals[q] <= gate ? 1 : 0;
        return MomentPrefix(columns.u, columns.v, columns.offset, inlier);
      };
      const MomentPrefix primary_prefix = prefixOf(primary_columns);
      const MomentPrefix all_prefix = prefixOf(all_columns);
      // The fit at point i over the measured points of `columns` within half_window of it
      // along the seam (as fitFrom's window), in constant time.
      auto longFitFrom = [&](size_t i, const MeasuredColumns& columns, const MomentPrefix& prefix,
                             long half_window) -> std::optional<LocalFit> {
        const std::vector<size_t>& index = columns.index;
        const long m = static_cast<long>(index.size());
        if (m == 0) return std::nullopt;
        const long start = std::lower_bound(index.begin(), index.end(), i) - index.begin();
        const long reach = std::min<long>(half_window, m);
        MomentPrefix::Moments sum;
        if (polyline.closed && 2 * reach >= m) {
          prefix.addRange(0, m, sum);
        } else {
          const long lo = polyline.closed ? start - reach : std::max(0L, start - reach);
          const long hi = polyline.closed ? start + reach : std::min(m, start + reach);
          if (lo < 0) {
            prefix.addRange(lo + m, m, sum);
            prefix.addRange(0, hi, sum);
          } else if (hi > m) {
            prefix.addRange(lo, m, sum);
            prefix.addRange(0, hi - m, sum);
          } else {
            prefix.addRange(lo, hi, sum);
          }
        }
        return prefix.fitAt(sum, points[i].reference);
      };
      // The window then grows (doubling, up to fit_max_half_window) while the fits'
      // confidence intervals (offset +- kIntervalSigmas sigma) still share a point: the rule
      // of the intersection of confidence intervals (Katkovnik). A longer window averages
      // out more of the texture's error where the offset stays affine (a plane, a straight
      // seam); where it does not, or where the fit would extrapolate, its interval leaves the
      // shorter ones' and the window stops growing. The level reached (0: the short window)
      // is then the median of the levels of the neighbours within kLevelMedianHalfSpan
      // along the seam, so that the fit does not switch windows from one point to the next.
      auto columnsFor = [&](size_t i) -> std::pair<const MeasuredColumns*, const MomentPrefix*> {
        if (used_all_of[i] && !all_columns.index.empty()) return {&all_columns, &all_prefix};
        return {&primary_columns, &primary_prefix};  // all_columns is empty when every one is primary
      };
      // Past an open polyline's last measurement the fit extrapolates from the measurements
      // at that end. When those lie along one line (the model is affine along it) the fit
      // knows nothing of the offset's change across that line, so a point more than
      // kMaxAcrossAxisPx across it is not output: the segment after a corner, where the
      // last measurements are the steep stretch before it (the PSVS polyline of texture 17:
      // 3.8 mm 17 px past the corner, the offset's trend across being 0.08 px per px).
      auto blindExtrapolation = [&](size_t i) {
        if (polyline.closed) return false;
        const MeasuredColumns& columns = *columnsFor(i).first;
        const std::vector<size_t>& index = columns.index;
        if (index.empty() || (i >= index.front() && i <= index.back())) return false;
        const size_t count = std::min(index.size(), static_cast<size_t>(options.fit_half_window));
        const size_t from = i < index.front() ? 0 : index.size() - count;
        if (count == 1) {  // a constant: blind every way
          return cv::norm(points[i].reference - cv::Point2d(columns.u[from], columns.v[from])) > kMaxAcrossAxisPx;
        }
        const PointScatter last = scatterOf([&](const auto& visit) {
          for (size_t q = from; q < from + count; ++q) visit(cv::Point2d(columns.u[q], columns.v[q]));
        });
        if (last.shape.planar) return false;
        const cv::Point2d d = points[i].reference - last.mean;
        return std::abs(d.x * last.shape.axis_y - d.y * last.shape.axis_x) > kMaxAcrossAxisPx;
      };
      // Levels 1.. are the longer windows; their fits are kept for the median's choice.
      int level_count = 1;
      for (long w = 2L * options.fit_half_window; w <= options.fit_max_half_window; w *= 2) ++level_count;
      std::vector<int> levels(n, -1);  // -1: no short fit
      std::vector<LocalFit> level_fits(n * static_cast<size_t>(level_count));
      for (size_t i = 0; i < n; ++i) {
        if (!short_fits[i]) continue;
        const auto [columns, prefix] = columnsFor(i);
        double low = short_fits[i]->offset - kIntervalSigmas * short_fits[i]->sigma;
        double high = short_fits[i]->offset + kIntervalSigmas * short_fits[i]->sigma;
        // A point without a measurement of its own, between measurements: the short window's
        // interval does not bound the longer ones. Its 12 measurements on each side lie at
        // the gap's two ends, where the texture's error is correlated along the seam, so
        // its standard error is far too small: on the unseen PSVS square of texture 25 the
        // top side, measured only at its corners, was fitted 0.41-0.46 px off with a
        // standard error of 0.04 px, and the window of 48 measurements a side, 0.005 px off,
        // lay outside that interval.
        // Nor does a window whose half width (in measurements) is shorter than the gap (the
        // samples between the measurements around the point): the unseen PSVS dark arc of
        // texture 22, 45 samples without a measurement at its top, was fitted 0.5 px off at
        // 24 measurements a side and 0.04-0.06 px at 96.
        long gap_samples = 0;
        if (nearest_of[i] > 0 && (polyline.closed || (i > columns->index.front() && i < columns->index.back()))) {
          low = -std::numeric_limits<double>::infinity();
          high = std::numeric_limits<double>::infinity();
          const std::vector<size_t>& index = columns->index;
          const auto m = static_cast<long>(index.size());
          const long after = std::lower_bound(index.begin(), index.end(), i) - index.begin();
          const auto next = static_cast<long>(index[static_cast<size_t>(after % m)]);
          const auto last = static_cast<long>(index[static_cast<size_t>((after - 1 + m) % m)]);
          const auto period = static_cast<long>(n);
          gap_samples = ((next - last) % period + period) % period;
        }
        levels[i] = 0;
        for (int level = 1; level < level_count; ++level) {
          const std::optional<LocalFit> wider =
              longFitFrom(i, *columns, *prefix, static_cast<long>(options.fit_half_window) << level);
          if (!wider) break;
          if ((static_cast<long>(options.fit_half_window) << level) < gap_samples) {
            levels[i] = level;
            level_fits[i * static_cast<size_t>(level_count) + static_cast<size_t>(level)] = *wider;
            continue;
          }
          low = std::max(low, wider->offset - kIntervalSigmas * wider->sigma);
          high = std::min(high, wider->offset + kIntervalSigmas * wider->sigma);
          if (low > high) break;
          levels[i] = level;
          level_fits[i * static_cast<size_t>(level_count) + static_cast<size_t>(level)] = *wider;
        }
      }
      // The median level over the neighbours, by counting (a handful of levels): a sliding
      // histogram along the seam.
      std::vector<int> level_histogram(static_cast<size_t>(level_count), 0);
      const long count = static_cast<long>(n);
      // Seam position j as an index: around a closed seam, -1 past an open one's ends.
      auto seamIndex = [&](long j) -> long {
        if (polyline.closed) return ((j % count) + count) % count;
        return j >= 0 && j < count ? j : -1;
      };
      auto levelAt = [&](long j) {
        j = seamIndex(j);
        return j >= 0 ? levels[static_cast<size_t>(j)] : -1;
      };
      auto countLevel = [&](long j, int change) {
        if (const int level = levelAt(j); level >= 0) level_histogram[static_cast<size_t>(level)] += change;
      };
      // A closed seam shorter than the median's span counts each point once.
      const long span = polyline.closed ? std::min(kLevelMedianHalfSpan, (count - 1) / 2) : kLevelMedianHalfSpan;
      for (long step = -span; step <= span; ++step) countLevel(step, +1);
      auto medianLevel = [&]() {
        int total = 0;
        for (int h : level_histogram) total += h;
        int below = 0;
        for (int level = 0; level < level_count; ++level) {
          below += level_histogram[static_cast<size_t>(level)];
          if (2 * below > total) return level;
        }
        return 0;
      };
      for (size_t i = 0; i < n; ++i) {
        if (i > 0) {  // slide the median's window by one point
          countLevel(static_cast<long>(i) - 1 - span, -1);
          countLevel(static_cast<long>(i) + span, +1);
        }
        if (!reference[k][i].on_seam) {  // never output: counted with the dropped points
          ++result.dropped_points;
          continue;
        }
        const long nearest = nearest_of[i];
        const bool used_all = used_all_of[i] != 0;
        if (!short_fits[i] || blindExtrapolation(i)) {
          ++result.dropped_points;
          continue;
        }
        std::optional<LocalFit> maybe_fit = short_fits[i];
        if (const int level = medianLevel(); level > 0) {
          if (level <= levels[i]) {
            maybe_fit = level_fits[i * static_cast<size_t>(level_count) + static_cast<size_t>(level)];
          } else {
            const auto [columns, prefix] = columnsFor(i);
            const auto wider = longFitFrom(i, *columns, *prefix, static_cast<long>(options.fit_half_window) << level);
            if (wider) maybe_fit = wider;
          }
        }
        const LocalFit& fit = *maybe_fit;
        const bool measured_here = measured[i] && (used_all || !shallow[i]);
        MatchedPoint point = points[i];
        if (!measured_here) {  // a shallow measurement the fit did not use
          point.interpolated = true;
          point.measured_offset = std::numeric_limits<double>::quiet_NaN();
        }
        // Canny puts a step's pixel within about a pixel of its gradient peak. An unmatched
        // sample whose row crossing lies farther than that across the seam found another
        // feature in the wide window (the plate's outline 5 px along the row of a step 30
        // deg from it; 1.6 mm off): no match confirms it, so it is placed on its pixel. A
        // shallow sample's column crossing that far (a texture edge 5.5 px down the column at
        // a step arc's end, 2.3 mm off) is dropped instead: where a step turns shallow Canny's
        // staircase leaves pixels up to 2 px off it, so the pixel is no better.
        if (!measured[i] && profile == SeamProfile::kStep) {
          const cv::Point pixel = polyline.pixels[i];
          const cv::Point2d& normal = reference[k][i].normal;
          if (reference[k][i].refined && std::abs((point.reference.x - pixel.x) * normal.x) > kMaxStepShiftPx) {
            point.reference = cv::Point2d(pixel);
          }
          if (reference[k][i].row_refined && std::abs((point.reference.y - pixel.y) * normal.y) > kMaxStepShiftPx) {
            ++result.dropped_points;
            continue;
          }
        }
        // An unmatched steep sample between two matched ones a few samples away: its crossing
        // is confirmed by nothing, theirs by the other view. Far across the seam from the line
        // between them while its edge pixel is near it (the texture pulled the crossing: the
        // weld scene's zig-zag at row 297, 1.2 px along the row beside its neighbours,
        // lengthened the 3D path there by a 28 % step) it takes that line's position.
        if (!measured[i] && reference[k][i].steep) {
          // The nearest matched steep sample within kMaxUnmatchedNeighbourSteps that way.
          auto measuredNeighbour = [&](long direction) -> long {
            for (long step = 1; step <= kMaxUnmatchedNeighbourSteps; ++step) {
              const long j = seamIndex(static_cast<long>(i) + direction * step);
              if (j < 0) return -1;
              if (measured[static_cast<size_t>(j)] && reference[k][static_cast<size_t>(j)].steep) return j;
            }
            return -1;
          };
          const long before = measuredNeighbour(-1), after = measuredNeighbour(+1);
          if (before >= 0 && after >= 0) {
            const cv::Point2d a = points[static_cast<size_t>(before)].reference;
            const cv::Point2d b = points[static_cast<size_t>(after)].reference;
            // Steps along the seam to each (around a closed seam's start too).
            const long steps_before = (static_cast<long>(i) - before + count) % count;
            const long steps_after = (after - static_cast<long>(i) + count) % count;
            const double t = static_cast<double>(steps_before) / static_cast<double>(steps_before + steps_after);
            const cv::Point2d between = a + t * (b - a);
            const cv::Point2d normal = reference[k][i].normal;
            const cv::Point2d pixel(polyline.pixels[i]);
            if (std::abs((point.reference - between).dot(normal)) > kMaxUnmatchedShiftPx &&
                std::abs((pixel - between).dot(normal)) <= kMaxUnmatchedPixelShiftPx) {
              point.reference = between;
            }
          }
        }
        point.offset = fit.offset;
        point.sigma_offset_px = std::max(fit.sigma, 0.01);
        point.fit_residual_px = measured_here ? std::abs(point.measured_offset - fit.offset) : fit.rms;
        const double other_u = point.reference.x + fit.offset;
        point.other = {other_u, geometry.otherRow(role, point.reference, other_u)};
        point.confidence = (measured_here ? 1.0 : 0.6) * std::exp(-point.fit_residual_px / 0.5) *
                           std::exp(-std::max(0.0, static_cast<double>(nearest) - 1.0) / options.max_extrapolation_px);
        // A fitted offset outside the rig's range is a point outside the depth range: not
        // this seam's copy (or a fit gone astray). Counted, never output.
        const auto range = geometry.offsetRange(role, point.reference);
        if (point.offset < range.first - kOffsetRangeTolerancePx ||
            point.offset > range.second + kOffsetRangeTolerancePx) {
          ++result.out_of_range_points;
          continue;
        }
        kept.push_back(point);
      }
    } else {
      result.dropped_points += static_cast<int>(n);
    }
    result.dropped_points += static_cast<int>(dropOffsetSpikes(kept, polyline.closed));
    // A polyline that outputs points for under kMinKeptShare of its pixels is mostly off the
    // seam (a spur of texture edges): the points left are where the texture passed the tests,
    // not the seam (session 16: the stereo step square of texture 2 kept 2 of a 109-px spur,
    // 16.6 mm off).
    if (!kept.empty() && static_cast<double>(kept.size()) < kMinKeptShare * static_cast<double>(n)) {
      result.dropped_points += static_cast<int>(kept.size());
      kept.clear();
    }
    if (!kept.empty()) result.polylines.push_back(std::move(kept));
  }
  if (measured_total == 0) {
    return Status::error(
        "the seam runs along the scanlines everywhere (or its copy was not found): no unique correspondence");
  }
  // Too few direct matches: what the fit would output is extrapolation, not measurement.
  // Measurable: steep and refined along the row, or near the scanlines (not within 4 deg)
  // and refined along the column; a seam whose rows are too ragged to fit is then refused
  // rather than extrapolated from a few points.
  size_t measurable_samples = 0;
  for (const auto& samples : reference) {
    for (const auto& sample : samples) {
      const bool measurable =
          sample.steep ? sample.refined : sample.row_refined && std::abs(sample.normal.x) >= min_shallow_sine;
      measurable_samples += measurable && sample.on_seam ? 1 : 0;
    }
  }
  const size_t required = std::max<size_t>(
      kMinMeasuredPoints, static_cast<size_t>(std::ceil(kMinMeasuredShare * static_cast<double>(measurable_samples))));
  if (measured_total < required) {
    return Status::error(detail::concat("no reliable correspondence: only ", measured_total, " of the seam's ",
                                        measurable_samples, " measurable points matched the other view (need ",
                                        required, "); is the seam's copy inside the depth range ",
                                        geometry.depthRange().min_mm, "..", geometry.depthRange().max_mm, " mm?"));
  }
  const size_t considered = result.pointCount() + static_cast<size_t>(result.out_of_range_points);
  if (considered > 0 && result.out_of_range_points > kMaxOutOfRangeShare * static_cast<double>(considered)) {
    return Status::error(
        detail::concat("no correspondence within the depth range ", geometry.depthRange().min_mm, "..",
                       geometry.depthRange().max_mm, " mm", ": ", result.out_of_range_points, " of ", considered,
                       " points of the best match fall outside it (check the rig and --min-depth/--max-depth)"));
  }
  if (result.pointCount() == 0) return Status::error("no point of the seam could be matched");
  return result;
}

}  // namespace seampilot
