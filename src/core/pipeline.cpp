#include "seampilot/core/pipeline.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <list>
#include <mutex>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <system_error>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/yaml_text_check.h"

namespace seampilot {
namespace {

// ---------------------------------------------------------------------------------------------
// Parameter rules

// Shortest text that reads back to the same double ("3", "0.5", "1e-05").
std::string formatValue(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 64> buffer{};
  const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (error != std::errc()) return std::to_string(value);
  return std::string(buffer.data(), end);
}

bool isIntegral(double value) {
  return std::floor(value) == value;
}

// Thread-local temporaries, reused from run to run (same sizes each time, so no new pages).
enum class Scratch { kA, kB, kC, kD, kGreyInput, kCount };
cv::Mat& scratch(Scratch slot) {
  thread_local std::array<cv::Mat, static_cast<std::size_t>(Scratch::kCount)> mats;
  cv::Mat& mat = mats[static_cast<std::size_t>(slot)];
  if (mat.u != nullptr && mat.u->refcount > 1) mat.release();  // someone kept it: never write into it
  return mat;
}

// A rule returns what is wrong ("must be odd and >= 3") or an empty string.
using Rule = std::function<std::string(double)>;

Rule oddKsize() {
  return [](double v) -> std::string {
    if (!isIntegral(v)) return "must be an integer";
    if (v < 3 || std::fmod(v, 2.0) == 0.0) return "must be odd and >= 3";
    if (v > 255) return "must be <= 255";
    return {};
  };
}

Rule flag() {
  return [](double v) -> std::string { return (v == 0.0 || v == 1.0) ? std::string() : "must be 0 or 1"; };
}

Rule range(double low, double high, bool integer) {
  return [=](double v) -> std::string {
    if (integer && !isIntegral(v)) return "must be an integer";
    if (v < low || v > high) return "must be in [" + formatValue(low) + ", " + formatValue(high) + "]";
    return {};
  };
}

Rule oneOf(std::vector<int> allowed) {
  return [allowed = std::move(allowed)](double v) -> std::string {
    for (int a : allowed) {
      if (v == a) return {};
    }
    std::string text = "must be ";
    for (std::size_t i = 0; i < allowed.size(); ++i) {
      if (i > 0) text += (i + 1 == allowed.size()) ? " or " : ", ";
      text += std::to_string(allowed[i]);
    }
    return text;
  };
}

// ---------------------------------------------------------------------------------------------
// Op table

struct StepContext {
  const Pipeline& pipeline;
  const PipelineStep& step;
  std::size_t index;  // 0-based
  const RunOptions& options;

  [[nodiscard]] std::string prefix() const { return detail::concat("step ", index + 1, " (", step.op, "): "); }
  [[nodiscard]] Status error(const std::string& what) const { return Status::error(prefix() + what); }
  [[nodiscard]] double param(std::string_view name) const { return step.param(name); }
  [[nodiscard]] int intParam(std::string_view name) const { return static_cast<int>(step.param(name)); }
};

using RunFn = Status (*)(const StepContext&, const cv::Mat& in, cv::Mat& out);

struct ParamDef {
  OpParameter info;
  Rule rule;
};

struct OpDef {
  OpInfo info;
  std::vector<Rule> rules;  // parallel to info.parameters
  // Checks between parameters; returns what is wrong (without the step prefix) or "".
  std::function<std::string(const PipelineStep&)> cross_check;
  RunFn run = nullptr;
};

// `magnitude` (the output) stays, or becomes binary when the op's T > 0 (same as a following
// threshold(T)).
void finishMagnitude(const StepContext& context, cv::Mat& magnitude) {
  const double threshold = context.param("T");
  if (threshold > 0) cv::threshold(magnitude, magnitude, threshold, 255, cv::THRESH_BINARY);
}

// min(255, |dx| + |dy|) with the kernels unscaled: any nonzero response of a 0/255 image is
// >= 255, so a binary input gives a binary output (the seed's threshold-then-Roberts chain).
void l1Magnitude(const cv::Mat& dx, const cv::Mat& dy, cv::Mat& magnitude) {
  cv::Mat& abs_x = scratch(Scratch::kC);
  cv::Mat& abs_y = scratch(Scratch::kD);
  cv::convertScaleAbs(dx, abs_x);
  cv::convertScaleAbs(dy, abs_y);
  cv::add(abs_x, abs_y, magnitude);
}

cv::Mat squareKernel(int ksize) {
  return cv::getStructuringElement(cv::MORPH_RECT, cv::Size(ksize, ksize));
}

Status runMorphology(const StepContext& context, const cv::Mat& in, cv::Mat& out, int operation) {
  cv::morphologyEx(in, out, operation, squareKernel(context.intParam("ksize")), cv::Point(-1, -1),
                   context.intParam("iterations"), cv::BORDER_REPLICATE);
  return Status::ok();
}

}  // namespace

// Zhang-Suen thinning (Zhang & Suen 1984, as cv::ximgproc::thinning THINNING_ZHANGSUEN), 64
// pixels at a time: each sub-iteration's test is bit-sliced logic on the words of the row and
// the rows above and below. Only words whose neighbourhood changed are looked at again: each
// sub-iteration has its own list, a word leaves it once looked at and comes back when a pixel
// of its 3x3 neighbourhood is deleted (the result is the whole-image algorithm's,
// tests/core/pipeline_test.cpp checks it against one).
void zhangSuenThin(const cv::Mat& binary, cv::Mat& out) {
  const int rows = binary.rows;
  const int cols = binary.cols;
  // 64 pixels a word: a zero word on each side of a row and a zero row above and below (so
  // pixels on the image border thin too); bit b of word w of a row is its column 64 (w - 1) + b.
  const int row_words = (cols + 63) / 64;
  const int stride = row_words + 2;
  struct Scratch {
    std::vector<std::uint64_t> image;
    std::vector<std::uint8_t> listed;       // per word, bit k: in lists[k]
    std::array<std::vector<int>, 2> lists;  // per sub-iteration: the words to look at again
    std::vector<std::pair<int, std::uint64_t>> deletions;
  };
  thread_local Scratch scratch;
  auto& image = scratch.image;
  auto& listed = scratch.listed;
  auto& lists = scratch.lists;
  auto& deletions = scratch.deletions;
  image.assign(static_cast<std::size_t>((rows + 2) * stride), 0);
  listed.assign(image.size(), 0);
  for (auto& list : lists) list.clear();
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* src = binary.ptr<std::uint8_t>(y);
    std::uint64_t* dst = image.data() + (y + 1) * stride + 1;
    for (int w = 0; w < row_words; ++w) {
      const int begin = w * 64;
      const int end = std::min(cols, begin + 64);
      std::uint64_t bits = 0;
      int x = begin;
      for (; x + 8 <= end; x += 8) {
        std::uint64_t bytes;
        std::memcpy(&bytes, src + x, sizeof bytes);
        // The high bit of each byte set where the byte is nonzero, then the 8 high bits gathered.
        const std::uint64_t low7 = bytes & 0x7F7F7F7F7F7F7F7FULL;
        const std::uint64_t nonzero = ((low7 + 0x7F7F7F7F7F7F7F7FULL) | bytes) & 0x8080808080808080ULL;
        bits |= ((nonzero * 0x0002040810204081ULL) >> 56) << (x - begin);
      }
      for (; x < end; ++x) bits |= static_cast<std::uint64_t>(src[x] != 0) << (x - begin);
      dst[w] = bits;
    }
  }
  // Every word with foreground is looked at in both sub-iterations at first.
  for (int index = 0; index < static_cast<int>(image.size()); ++index) {
    if (image[static_cast<std::size_t>(index)] == 0) continue;
    lists[0].push_back(index);
    lists[1].push_back(index);
    listed[static_cast<std::size_t>(index)] = 3;
  }
  // A word is looked at again when a pixel of its 3x3 neighbourhood was deleted (words without
  // foreground never gain any).
  auto relist = [&](int index) {
    const auto i = static_cast<std::size_t>(index);
    if (image[i] == 0 || listed[i] == 3) return;
    const auto missing = static_cast<std::uint8_t>(~listed[i] & 3);
    listed[i] = 3;
    if (missing & 1) lists[0].push_back(index);
    if (missing & 2) lists[1].push_back(index);
  };
  auto markAround = [&](int index, std::uint64_t deleted) {
    for (int centre : {index - stride, index, index + stride}) {
      relist(centre);
      if (deleted & 1) relist(centre - 1);
      if (deleted >> 63) relist(centre + 1);
    }
  };
  bool changed = true;
  while (changed) {
    changed = false;
    for (int iteration = 0; iteration < 2; ++iteration) {
      const auto bit = static_cast<std::uint8_t>(1 << iteration);
      auto& list = lists[static_cast<std::size_t>(iteration)];
      deletions.clear();
      for (int index : list) {
        listed[static_cast<std::size_t>(index)] &= static_cast<std::uint8_t>(~bit);
        const std::uint64_t here = image[static_cast<std::size_t>(index)];
        if (here == 0) continue;
        const std::uint64_t* up = image.data() + index - stride;
        const std::uint64_t* mid = image.data() + index;
        const std::uint64_t* down = image.data() + index + stride;
        // Bit b of a mask: that neighbour of the pixel at bit b.
        const std::uint64_t p2 = up[0];
        const std::uint64_t p3 = (up[0] >> 1) | (up[1] << 63);
        const std::uint64_t p4 = (mid[0] >> 1) | (mid[1] << 63);
        const std::uint64_t p5 = (down[0] >> 1) | (down[1] << 63);
        const std::uint64_t p6 = down[0];
        const std::uint64_t p7 = (down[0] << 1) | (down[-1] >> 63);
        const std::uint64_t p8 = (mid[0] << 1) | (mid[-1] >> 63);
        const std::uint64_t p9 = (up[0] << 1) | (up[-1] >> 63);
        // B, the neighbour count, bit-sliced by full adders.
        const std::uint64_t s0 = p2 ^ p3 ^ p4, c0 = (p2 & p3) | (p4 & (p2 ^ p3));
        const std::uint64_t s1 = p5 ^ p6 ^ p7, c1 = (p5 & p6) | (p7 & (p5 ^ p6));
        const std::uint64_t s2 = p8 ^ p9, c2 = p8 & p9;
        const std::uint64_t bit0 = s0 ^ s1 ^ s2, k0 = (s0 & s1) | (s2 & (s0 ^ s1));
        const std::uint64_t t0 = c0 ^ c1 ^ c2, d0 = (c0 & c1) | (c2 & (c0 ^ c1));
        const std::uint64_t bit1 = t0 ^ k0, d1 = t0 & k0;
        const std::uint64_t bit2 = d0 ^ d1, bit3 = d0 & d1;
        const std::uint64_t count_2_to_6 = (bit1 | bit2) & ~bit3 & ~(bit2 & bit1 & bit0);
        // A, the 0 -> 1 transitions around P2..P9, P2: exactly one.
        std::uint64_t one = 0, two = 0;
        for (std::uint64_t rise : {~p2 & p3, ~p3 & p4, ~p4 & p5, ~p5 & p6, ~p6 & p7, ~p7 & p8, ~p8 & p9, ~p9 & p2}) {
          two |= one & rise;
          one |= rise;
        }
        const std::uint64_t side =
            iteration == 0 ? ~(p2 & p4 & p6) & ~(p4 & p6 & p8) : ~(p2 & p4 & p8) & ~(p2 & p6 & p8);
        const std::uint64_t deleted = here & count_2_to_6 & one & ~two & side;
        if (deleted != 0) deletions.emplace_back(index, deleted);
      }
      list.clear();
      if (deletions.empty()) continue;
      changed = true;
      for (const auto& [index, deleted] : deletions) image[static_cast<std::size_t>(index)] &= ~deleted;
      for (const auto& [index, deleted] : deletions) markAround(index, deleted);
    }
  }
  // Each byte of a word as the 8 pixels it holds, 0 or 255.
  static const std::array<std::array<std::uint8_t, 8>, 256> expanded = [] {
    std::array<std::array<std::uint8_t, 8>, 256> table{};
    for (std::size_t bits = 0; bits < 256; ++bits) {
      for (std::size_t b = 0; b < 8; ++b) table[bits][b] = ((bits >> b) & 1) ? 255 : 0;
    }
    return table;
  }();
  out.create(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y) {
    const std::uint64_t* src = image.data() + (y + 1) * stride + 1;
    std::uint8_t* dst = out.ptr<std::uint8_t>(y);
    for (int w = 0; w < row_words; ++w) {
      const int begin = w * 64;
      const int count = std::min(64, cols - begin);
      const std::uint64_t bits = src[w];
      int b = 0;
      for (; b + 8 <= count; b += 8) std::memcpy(dst + begin + b, expanded[(bits >> b) & 0xFF].data(), 8);
      for (; b < count; ++b) dst[begin + b] = ((bits >> b) & 1) ? 255 : 0;
    }
  }
}

namespace {

// Laplacian of Gaussian (seed 001 eq. 16, computed as a Gaussian then the 3x3 Laplacian) and
// its zero crossings: between two 4-neighbours whose responses differ in sign, the one closer
// to zero is marked when the edge contrast there reaches T. Contrast = gradient of the
// smoothed image x sqrt(2 pi) sigma, which is the step height for an ideal step edge.
void laplacianOfGaussianZeroCrossings(const cv::Mat& grey, double sigma, double min_contrast, cv::Mat& out) {
  cv::Mat& smooth = scratch(Scratch::kA);
  grey.convertTo(scratch(Scratch::kB), CV_32F);
  cv::GaussianBlur(scratch(Scratch::kB), smooth, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  cv::Mat& response = scratch(Scratch::kB);
  cv::Laplacian(smooth, response, CV_32F, 1, 1.0, 0.0, cv::BORDER_REPLICATE);
  out.create(grey.size(), CV_8UC1);
  out.setTo(0);
  const int rows = grey.rows;
  const int cols = grey.cols;
  const double contrast_per_gradient = std::sqrt(2.0 * std::numbers::pi) * sigma;
  const double min_gradient_squared = std::pow(min_contrast / contrast_per_gradient, 2);
  auto mark = [&](int y, int x) {
    std::uint8_t& pixel = out.at<std::uint8_t>(y, x);
    if (pixel) return;
    const float* row = smooth.ptr<float>(y);
    const double gx = 0.5 * (row[std::min(x + 1, cols - 1)] - row[std::max(x - 1, 0)]);
    const double gy = 0.5 * (smooth.at<float>(std::min(y + 1, rows - 1), x) - smooth.at<float>(std::max(y - 1, 0), x));
    if (gx * gx + gy * gy >= min_gradient_squared) pixel = 255;
  };
  for (int y = 0; y < rows; ++y) {
    const float* row = response.ptr<float>(y);
    const float* below = y + 1 < rows ? response.ptr<float>(y + 1) : nullptr;
    for (int x = 0; x < cols; ++x) {
      const float here = row[x];
      if (x + 1 < cols && (here > 0) != (row[x + 1] > 0)) {
        if (std::abs(here) <= std::abs(row[x + 1])) {
          mark(y, x);
        } else {
          mark(y, x + 1);
        }
      }
      if (below != nullptr && (here > 0) != (below[x] > 0)) {
        if (std::abs(here) <= std::abs(below[x])) {
          mark(y, x);
        } else {
          mark(y + 1, x);
        }
      }
    }
  }
}

// Subtract reference images, read once per file version.
class ReferenceImageCache {
 public:
  Result<cv::Mat> get(const std::filesystem::path& path) {
    std::error_code error;
    const auto modified = std::filesystem::last_write_time(path, error);
    if (error) return Status::error("cannot read image: " + error.message());
    const auto size = std::filesystem::file_size(path, error);
    if (error) return Status::error("cannot read image: " + error.message());
    const std::string key = path.string();
    {
      std::lock_guard lock(mutex_);
      for (auto it = entries_.begin(); it != entries_.end(); ++it) {
        if (it->key == key && it->modified == modified && it->size == size) {
          entries_.splice(entries_.begin(), entries_, it);
          return entries_.front().image;
        }
      }
    }
    auto image = readImageFile(key);
    if (!image) return image.status();
    Result<cv::Mat> prepared = Pipeline::prepareInput(*image);
    if (!prepared) return prepared.status();
    std::lock_guard lock(mutex_);
    std::erase_if(entries_, [&](const Entry& entry) { return entry.key == key; });
    entries_.push_front({key, modified, size, *prepared});
    if (entries_.size() > kCapacity) entries_.pop_back();
    return *prepared;
  }

 private:
  struct Entry {
    std::string key;
    std::filesystem::file_time_type modified;
    std::uintmax_t size = 0;
    cv::Mat image;
  };
  static constexpr std::size_t kCapacity = 8;
  std::mutex mutex_;
  std::list<Entry> entries_;  // most recently used first
};

ReferenceImageCache& referenceImageCache() {
  static ReferenceImageCache cache;
  return cache;
}

std::filesystem::path resolveImage(const Pipeline& pipeline, const std::string& name) {
  const std::filesystem::path path(name);
  if (path.is_absolute() || pipeline.base_directory.empty()) return path;
  return pipeline.base_directory / path;
}

Status runSubtract(const StepContext& context, const cv::Mat& in, cv::Mat& out) {
  const std::string& name = context.step.image_param;
  cv::Mat reference;
  if (auto it = context.options.images.find(name); it != context.options.images.end()) {
    Result<cv::Mat> prepared = Pipeline::prepareInput(it->second);
    if (!prepared) return context.error("image '" + name + "' (in memory): " + prepared.message());
    reference = *prepared;
  } else {
    const std::filesystem::path path = resolveImage(context.pipeline, name);
    Result<cv::Mat> loaded = referenceImageCache().get(path);
    if (!loaded) return context.error("image '" + name + "' (" + path.string() + "): " + loaded.message());
    reference = *loaded;
  }
  if (reference.size() != in.size()) {
    return context.error(detail::concat("image '", name, "' is ", reference.cols, "x", reference.rows,
                                        " but the image it is subtracted from is ", in.cols, "x", in.rows));
  }
  if (reference.channels() != in.channels()) {
    cv::Mat converted;
    cv::cvtColor(reference, converted, in.channels() == 1 ? cv::COLOR_BGR2GRAY : cv::COLOR_GRAY2BGR);
    reference = converted;
  }
  if (context.param("absolute") != 0.0) {
    cv::absdiff(in, reference, out);
  } else {
    cv::subtract(in, reference, out);
  }
  return Status::ok();
}

Status runRoberts(const StepContext& context, const cv::Mat& in, cv::Mat& out) {
  // min(255, |I(x,y) - I(x+1,y+1)| + |I(x+1,y) - I(x,y+1)|); the last row and column repeat,
  // so the response sits on the pixel before the step.
  cv::Mat& magnitude = out;
  magnitude.create(in.size(), CV_8UC1);
  const int rows = in.rows;
  const int cols = in.cols;
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* r0 = in.ptr<std::uint8_t>(y);
    const std::uint8_t* r1 = in.ptr<std::uint8_t>(std::min(y + 1, rows - 1));
    std::uint8_t* dst = magnitude.ptr<std::uint8_t>(y);
    for (int x = 0; x + 1 < cols; ++x) {
      const int a = std::abs(int(r0[x]) - int(r1[x + 1]));
      const int b = std::abs(int(r0[x + 1]) - int(r1[x]));
      dst[x] = static_cast<std::uint8_t>(std::min(a + b, 255));
    }
    const int last = cols - 1;
    dst[last] = static_cast<std::uint8_t>(std::min(2 * std::abs(int(r0[last]) - int(r1[last])), 255));
  }
  finishMagnitude(context, magnitude);
  return Status::ok();
}

Status runSobel(const StepContext& context, const cv::Mat& in, cv::Mat& out) {
  const int ksize = context.intParam("ksize");
  const int depth = ksize <= 5 ? CV_16S : CV_32F;  // 7x7 sums overflow 16 bits
  cv::Mat& dx = scratch(Scratch::kA);
  cv::Mat& dy = scratch(Scratch::kB);
  cv::Sobel(in, dx, depth, 1, 0, ksize, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(in, dy, depth, 0, 1, ksize, 1.0, 0.0, cv::BORDER_REPLICATE);
  l1Magnitude(dx, dy, out);
  finishMagnitude(context, out);
  return Status::ok();
}

Status runPrewitt(const StepContext& context, const cv::Mat& in, cv::Mat& out) {
  static const cv::Mat derivative = (cv::Mat_<float>(1, 3) << -1, 0, 1);
  static const cv::Mat smoothing = (cv::Mat_<float>(1, 3) << 1, 1, 1);
  cv::Mat& dx = scratch(Scratch::kA);
  cv::Mat& dy = scratch(Scratch::kB);
  cv::sepFilter2D(in, dx, CV_16S, derivative, smoothing, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  cv::sepFilter2D(in, dy, CV_16S, smoothing, derivative, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  l1Magnitude(dx, dy, out);
  finishMagnitude(context, out);
  return Status::ok();
}

Status runLaplacian(const StepContext& context, const cv::Mat& in, cv::Mat& out) {
  const int ksize = context.intParam("ksize");
  cv::Mat& response = scratch(Scratch::kA);
  cv::Laplacian(in, response, ksize <= 3 ? CV_16S : CV_32F, ksize, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::convertScaleAbs(response, out);
  finishMagnitude(context, out);
  return Status::ok();
}

Status runThin(const StepContext& context, const cv::Mat& in, cv::Mat& out) {
  if (!isBinaryImage(in)) {
    return context.error(
        "the input is not binary (values other than 0 and 255); put threshold, otsu, adaptive, "
        "canny or an edge op with T > 0 before thin");
  }
  zhangSuenThin(in, out);
  return Status::ok();
}

Status runChannel(const StepContext& context, const cv::Mat& in, cv::Mat& out) {
  const int index = context.intParam("index");
  if (index >= in.channels()) {
    return context.error(detail::concat("index = ", index, " but the image has ", in.channels(),
                                        in.channels() == 1 ? " channel" : " channels"));
  }
  if (in.channels() == 1) {
    out = in;
  } else {
    cv::extractChannel(in, out, index);
  }
  return Status::ok();
}

std::string gaussianCheck(const PipelineStep& step) {
  if (step.param("ksize") == 0 && step.param("sigma") == 0) return "ksize and sigma cannot both be 0";
  return {};
}

std::string cannyCheck(const PipelineStep& step) {
  if (step.param("low") > step.param("high")) {
    return "low = " + formatValue(step.param("low")) + " must be <= high = " + formatValue(step.param("high"));
  }
  return {};
}

OpDef makeOp(std::string name, bool needs_grey, std::string output, std::string summary, std::vector<ParamDef> params,
             RunFn run) {
  OpDef op;
  op.info.name = std::move(name);
  op.info.needs_grey = needs_grey;
  op.info.output = std::move(output);
  op.info.summary = std::move(summary);
  for (ParamDef& param : params) {
    op.info.parameters.push_back(std::move(param.info));
    op.rules.push_back(std::move(param.rule));
  }
  op.run = run;
  return op;
}

ParamDef magnitudeThreshold() {
  return {{"T", 0, "0: output the magnitude; 1..255: binary, 255 where magnitude > T"}, range(0, 255, false)};
}
ParamDef invertFlag(const char* what) {
  return {{"invert", 0, std::string("1: ") + what}, flag()};
}
ParamDef morphKsize() {
  return {{"ksize", 3, "square structuring element side, odd 3..255"}, oddKsize()};
}
ParamDef morphIterations() {
  return {{"iterations", 1, "1..100"}, range(1, 100, true)};
}

std::vector<OpDef> buildOps() {
  std::vector<OpDef> ops;
  const char* kSame = "same type as its input";
  ops.push_back(makeOp("grayscale", false, "grey 8-bit", "BGR to grey (cv::COLOR_BGR2GRAY); grey stays", {},
                       [](const StepContext&, const cv::Mat& in, cv::Mat& out) {
                         if (in.channels() == 1) {
                           out = in;
                         } else {
                           cv::cvtColor(in, out, cv::COLOR_BGR2GRAY);
                         }
                         return Status::ok();
                       }));
  ops.push_back(makeOp("mean", false, kSame, "mean of the ksize x ksize window (box filter)",
                       {{{"ksize", 3, "window side, odd 3..255"}, oddKsize()}},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         const int k = c.intParam("ksize");
                         if (k <= 7) {  // separable 1/k taps beat OpenCV's box filter for small windows
                           const cv::Mat taps(1, k, CV_32F, cv::Scalar(1.0 / k));
                           cv::sepFilter2D(in, out, CV_8U, taps, taps, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
                         } else {
                           cv::blur(in, out, cv::Size(k, k), cv::Point(-1, -1), cv::BORDER_REPLICATE);
                         }
                         return Status::ok();
                       }));
  ops.push_back(makeOp("median", false, kSame, "median filter (cv::medianBlur)",
                       {{{"ksize", 3, "window side, odd 3..255"}, oddKsize()}},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         cv::medianBlur(in, out, c.intParam("ksize"));
                         return Status::ok();
                       }));
  OpDef gaussian =
      makeOp("gaussian", false, kSame, "Gaussian blur (cv::GaussianBlur)",
             {{{"ksize", 3, "window side: odd 3..255, or 0 = from sigma"},
               [](double v) -> std::string {
                 if (!isIntegral(v)) return "must be an integer";
                 if (v == 0) return {};
                 if (v < 3 || std::fmod(v, 2.0) == 0.0) return "must be 0 (from sigma) or odd and >= 3";
                 if (v > 255) return "must be <= 255";
                 return {};
               }},
              {{"sigma", 0, "standard deviation in px, 0..100; 0 = from ksize (OpenCV's rule)"}, range(0, 100, false)}},
             [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
               const int k = c.intParam("ksize");
               const double sigma = c.param("sigma");
               cv::GaussianBlur(in, out, cv::Size(k, k), sigma, sigma, cv::BORDER_REPLICATE);
               return Status::ok();
             });
  gaussian.cross_check = gaussianCheck;
  ops.push_back(std::move(gaussian));
  ops.push_back(makeOp("equalize", true, "grey 8-bit", "histogram equalisation (cv::equalizeHist)", {},
                       [](const StepContext&, const cv::Mat& in, cv::Mat& out) {
                         cv::equalizeHist(in, out);
                         return Status::ok();
                       }));
  ops.push_back(makeOp("threshold", true, "binary 0/255", "255 where grey > T (cv::threshold)",
                       {{{"T", 128, "0..255"}, range(0, 255, false)}, invertFlag("255 where grey <= T")},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         cv::threshold(in, out, c.param("T"), 255,
                                       c.param("invert") != 0 ? cv::THRESH_BINARY_INV : cv::THRESH_BINARY);
                         return Status::ok();
                       }));
  ops.push_back(makeOp("otsu", true, "binary 0/255", "threshold chosen by Otsu's method", {invertFlag("inverted")},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         const int type = c.param("invert") != 0 ? cv::THRESH_BINARY_INV : cv::THRESH_BINARY;
                         cv::threshold(in, out, 0, 255, type | cv::THRESH_OTSU);
                         return Status::ok();
                       }));
  ops.push_back(makeOp("adaptive", true, "binary 0/255",
                       "255 where grey > (mean of the block x block window) - C (cv::adaptiveThreshold, MEAN_C)",
                       {{{"block", 11, "window side, odd 3..255"}, oddKsize()},
                        {{"C", 2, "offset subtracted from the local mean, -255..255"}, range(-255, 255, false)},
                        invertFlag("inverted")},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         const int type = c.param("invert") != 0 ? cv::THRESH_BINARY_INV : cv::THRESH_BINARY;
                         cv::adaptiveThreshold(in, out, 255, cv::ADAPTIVE_THRESH_MEAN_C, type, c.intParam("block"),
                                               c.param("C"));
                         return Status::ok();
                       }));
  ops.push_back(makeOp("roberts", true, "magnitude 8-bit, or binary 0/255 when T > 0",
                       "Roberts cross, min(255, |Gx| + |Gy|); a step of h gives 2h", {magnitudeThreshold()},
                       runRoberts));
  ops.push_back(makeOp("sobel", true, "magnitude 8-bit, or binary 0/255 when T > 0",
                       "Sobel (cv::Sobel, unscaled), min(255, |Gx| + |Gy|); a step of h gives 4h (ksize 3)",
                       {{{"ksize", 3, "aperture 1, 3, 5 or 7"}, oneOf({1, 3, 5, 7})}, magnitudeThreshold()}, runSobel));
  ops.push_back(makeOp("prewitt", true, "magnitude 8-bit, or binary 0/255 when T > 0",
                       "Prewitt, min(255, |Gx| + |Gy|); a step of h gives 3h", {magnitudeThreshold()}, runPrewitt));
  ops.push_back(
      makeOp("laplacian", true, "magnitude 8-bit, or binary 0/255 when T > 0",
             "min(255, |Laplacian|) (cv::Laplacian, unscaled); a step of h gives h (ksize 1) on each side",
             {{{"ksize", 1, "aperture 1 (3x3 4-neighbour), 3, 5 or 7"}, oneOf({1, 3, 5, 7})}, magnitudeThreshold()},
             runLaplacian));
  ops.push_back(makeOp(
      "log", true, "binary 0/255 (zero crossings, about 1 px wide)",
      "zero crossings of the Laplacian of Gaussian (seed 001 eq. 16) with contrast >= T",
      {{{"sigma", 2, "Gaussian standard deviation in px, 0.5..20"}, range(0.5, 20, false)},
       {{"T", 20, "minimum step contrast in grey levels, 0..255 (0 keeps every crossing)"}, range(0, 255, false)}},
      [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
        laplacianOfGaussianZeroCrossings(in, c.param("sigma"), c.param("T"), out);
        return Status::ok();
      }));
  OpDef canny = makeOp("canny", true, "binary 0/255 (1 px wide)", "Canny edges (cv::Canny, 3x3 Sobel)",
                       {{{"low", 50, "hysteresis low threshold, 0..10000"}, range(0, 10000, false)},
                        {{"high", 150, "hysteresis high threshold, low..10000"}, range(0, 10000, false)},
                        {{"L2", 0, "1: L2 gradient norm instead of L1"}, flag()}},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         cv::Canny(in, out, c.param("low"), c.param("high"), 3, c.param("L2") != 0);
                         return Status::ok();
                       });
  canny.cross_check = cannyCheck;
  ops.push_back(std::move(canny));
  ops.push_back(makeOp("dilate", false, kSame, "grey dilation (max), square element", {morphKsize(), morphIterations()},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         return runMorphology(c, in, out, cv::MORPH_DILATE);
                       }));
  ops.push_back(makeOp("erode", false, kSame, "grey erosion (min), square element", {morphKsize(), morphIterations()},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         return runMorphology(c, in, out, cv::MORPH_ERODE);
                       }));
  ops.push_back(makeOp(
      "open", false, kSame, "erosion then dilation", {morphKsize(), morphIterations()},
      [](const StepContext& c, const cv::Mat& in, cv::Mat& out) { return runMorphology(c, in, out, cv::MORPH_OPEN); }));
  ops.push_back(makeOp("close", false, kSame, "dilation then erosion", {morphKsize(), morphIterations()},
                       [](const StepContext& c, const cv::Mat& in, cv::Mat& out) {
                         return runMorphology(c, in, out, cv::MORPH_CLOSE);
                       }));
  ops.push_back(makeOp("thin", true, "binary 0/255, 1 px wide 8-connected skeleton",
                       "Zhang-Suen thinning of a binary input (255 = foreground)", {}, runThin));
  ops.push_back(makeOp("invert", false, kSame, "255 - value (cv::bitwise_not)", {},
                       [](const StepContext&, const cv::Mat& in, cv::Mat& out) {
                         cv::bitwise_not(in, out);
                         return Status::ok();
                       }));
  OpDef subtract = makeOp("subtract", false, kSame,
                          "subtracts a reference image of the same size (seed 000 Fig. 6), converted to the "
                          "input's channels",
                          {{{"absolute", 1, "1: |input - image|; 0: max(input - image, 0)"}, flag()}}, runSubtract);
  subtract.info.takes_image = true;
  ops.push_back(std::move(subtract));
  ops.push_back(makeOp("channel", false, "grey 8-bit",
                       "one channel of a colour image (0 = blue, 1 = green, 2 = red); grey input: index 0 only",
                       {{{"index", 0, "0..2"}, range(0, 2, true)}}, runChannel));
  return ops;
}

const std::vector<OpDef>& opDefs() {
  static const std::vector<OpDef> ops = buildOps();
  return ops;
}

const OpDef* findOpDef(std::string_view name) {
  for (const OpDef& op : opDefs()) {
    if (op.info.name == name) return &op;
  }
  return nullptr;
}

std::string knownOps() {
  std::string text;
  for (const OpDef& op : opDefs()) {
    if (!text.empty()) text += ", ";
    text += op.info.name;
  }
  return text;
}

std::string takesText(const OpDef& op) {
  std::string text;
  for (const OpParameter& p : op.info.parameters) {
    if (!text.empty()) text += ", ";
    text += p.name;
  }
  if (op.info.takes_image) text += text.empty() ? "image" : ", image";
  return text.empty() ? op.info.name + " takes no parameters" : op.info.name + " takes " + text;
}

std::string stepPrefix(std::size_t index, const std::string& op) {
  return op.empty() ? detail::concat("step ", index + 1, ": ") : detail::concat("step ", index + 1, " (", op, "): ");
}

Status validateStep(const PipelineStep& step, std::size_t index) {
  if (step.op.empty()) return Status::error(stepPrefix(index, "") + "op is missing");
  const OpDef* op = findOpDef(step.op);
  if (op == nullptr) {
    return Status::error(stepPrefix(index, "") + "unknown op '" + step.op + "' (known ops: " + knownOps() + ")");
  }
  const std::string prefix = stepPrefix(index, step.op);
  for (const auto& entry : step.params) {
    const std::string& name = entry.first;  // not a structured binding: clang 14 cannot capture those
    const double value = entry.second;
    const auto& params = op->info.parameters;
    const auto it = std::find_if(params.begin(), params.end(), [&](const OpParameter& p) { return p.name == name; });
    if (it == params.end()) {
      return Status::error(prefix + "unknown parameter '" + name + "' (" + takesText(*op) + ")");
    }
    if (!std::isfinite(value))
      return Status::error(prefix + name + " = " + formatValue(value) + " must be a finite number");
    const std::string what = op->rules[static_cast<std::size_t>(std::distance(params.begin(), it))](value);
    if (!what.empty()) return Status::error(prefix + name + " = " + formatValue(value) + " " + what);
  }
  if (op->info.takes_image && step.image_param.empty()) {
    return Status::error(prefix + "image is missing (the file of the reference image to subtract)");
  }
  if (!op->info.takes_image && !step.image_param.empty()) {
    return Status::error(prefix + "unknown parameter 'image' (" + takesText(*op) + ")");
  }
  if (op->cross_check) {
    const std::string what = op->cross_check(step);
    if (!what.empty()) return Status::error(prefix + what);
  }
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------
// YAML

std::string quoteYaml(const std::string& text) {
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

// OpenCV's parse errors read "(LINE): what" in err or func (the two are swapped in 4.6).
std::string describeParseError(const cv::Exception& e, int line_offset) {
  for (const std::string& text : {e.func, e.err}) {
    if (text.size() < 4 || text.front() != '(') continue;
    const auto close = text.find("): ");
    if (close == std::string::npos) continue;
    int line = 0;
    const auto [end, error] = std::from_chars(text.data() + 1, text.data() + close, line);
    if (error != std::errc() || end != text.data() + close) continue;
    return detail::concat("line ", line - line_offset, ": ", text.substr(close + 3));
  }
  return e.what();
}

// OpenCV's YAML reader takes "op: mean  # note" as the value "mean  # note": comments (a '#'
// at a line's start or after a blank, outside quotes) are cut before parsing; lines stay put.
std::string stripComments(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  char quote = 0;
  bool escaped = false;
  bool in_comment = false;
  char previous = '\n';
  for (char c : text) {
    if (c == '\n') {
      in_comment = false;
      quote = 0;
      escaped = false;
    } else if (in_comment) {
      continue;
    } else if (quote != 0) {
      if (quote == '"' && c == '\\' && !escaped) {
        escaped = true;
      } else {
        if (c == quote && !escaped) quote = 0;
        escaped = false;
      }
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (previous == '\n' || previous == ' ' || previous == '\t')) {
      in_comment = true;
      continue;
    }
    out += c;
    previous = c;
  }
  return out;
}

std::string nodeText(const cv::FileNode& node) {
  if (node.isString()) {
    std::string quoted = "'";  // (not "'" + s + "': GCC 12 warns -Wrestrict falsely)
    quoted += node.string();
    quoted += '\'';
    return quoted;
  }
  if (node.isInt() || node.isReal()) return formatValue(static_cast<double>(node));
  if (node.isSeq()) return "a list";
  if (node.isMap()) return "a map";
  return "nothing";
}

Result<Pipeline> parsePipeline(const cv::FileStorage& storage, const std::string& file) {
  const std::string prefix = file + ": ";
  const cv::FileNode root = storage.root();
  if (!root.isMap()) return Status::error(prefix + "expected the key 'steps' at the top level");
  const std::vector<std::string> root_keys = root.keys();
  for (std::size_t i = 0; i < root_keys.size(); ++i) {
    if (root_keys[i] != "steps") {
      return Status::error(prefix + "unknown key '" + root_keys[i] + "' (a pipeline file has only 'steps')");
    }
    if (i > 0) return Status::error(prefix + "key 'steps' appears twice");
  }
  const cv::FileNode steps_node = root["steps"];
  if (steps_node.empty() && !steps_node.isSeq() && !steps_node.isString()) {
    return Status::error(prefix + "key 'steps' is missing");
  }
  if (!steps_node.isSeq()) {
    // "steps:" with nothing after it reads as the string "...".
    if (steps_node.isString() && steps_node.string() == "...") {
      return Status::error(prefix + "'steps' is empty (write 'steps: []' for a pipeline without steps)");
    }
    return Status::error(prefix + "'steps' must be a list such as '- { op: gaussian, ksize: 3 }' (got " +
                         nodeText(steps_node) + ")");
  }
  Pipeline pipeline;
  std::size_t index = 0;
  for (auto it = steps_node.begin(); it != steps_node.end(); ++it, ++index) {
    const cv::FileNode node = *it;
    if (!node.isMap()) {
      return Status::error(prefix + stepPrefix(index, "") + "expected a map such as { op: gaussian, ksize: 3 } (got " +
                           nodeText(node) + ")");
    }
    const std::vector<std::string> keys = node.keys();
    for (std::size_t k = 0; k < keys.size(); ++k) {
      if (std::find(keys.begin(), keys.begin() + static_cast<std::ptrdiff_t>(k), keys[k]) !=
          keys.begin() + static_cast<std::ptrdiff_t>(k)) {
        return Status::error(prefix + stepPrefix(index, "") + "key '" + keys[k] + "' appears twice");
      }
    }
    PipelineStep step;
    const cv::FileNode op_node = node["op"];
    if (op_node.empty() && !op_node.isString())
      return Status::error(prefix + stepPrefix(index, "") + "key 'op' is missing");
    if (!op_node.isString()) {
      return Status::error(prefix + stepPrefix(index, "") + "op must be a name such as gaussian (got " +
                           nodeText(op_node) + ")");
    }
    step.op = op_node.string();
    const OpDef* op = findOpDef(step.op);
    if (op == nullptr) {
      return Status::error(prefix + stepPrefix(index, "") + "unknown op '" + step.op + "' (known ops: " + knownOps() +
                           ")");
    }
    const std::string step_prefix = prefix + stepPrefix(index, step.op);
    for (const std::string& key : keys) {
      if (key == "op") continue;
      const cv::FileNode value = node[key];
      if (key == "image" && op->info.takes_image) {
        if (!value.isString() || value.string().empty()) {
          return Status::error(step_prefix + "image must be a file name (got " + nodeText(value) + ")");
        }
        step.image_param = value.string();
        continue;
      }
      const auto& params = op->info.parameters;
      if (std::none_of(params.begin(), params.end(), [&](const OpParameter& p) { return p.name == key; })) {
        return Status::error(step_prefix + "unknown key '" + key + "' (" + takesText(*op) + ")");
      }
      if (value.isInt()) {
        step.params[key] = static_cast<int>(value);
      } else if (value.isReal()) {
        step.params[key] = static_cast<double>(value);
      } else {
        return Status::error(step_prefix + key + " must be a number (got " + nodeText(value) + ")");
      }
    }
    pipeline.steps.push_back(std::move(step));
  }
  return pipeline;
}

Result<cv::Mat> convertForOp(const OpDef& op, const cv::Mat& previous) {
  Result<cv::Mat> prepared = Pipeline::prepareInput(previous);
  if (!prepared) return prepared;
  if (op.info.needs_grey && prepared->channels() == 3) {
    cv::Mat& grey = scratch(Scratch::kGreyInput);
    cv::cvtColor(*prepared, grey, cv::COLOR_BGR2GRAY);
    return grey;
  }
  return prepared;
}

int outputType(const OpDef& op, const cv::Mat& in) {
  const bool grey_out = op.info.needs_grey || op.info.name == "grayscale" || op.info.name == "channel";
  return grey_out ? CV_8UC1 : in.type();
}

}  // namespace

// A buffer is handed out again only when the pool holds its only reference, so an output the
// caller still has (or any header or ROI of it) is never written.
class PipelineBuffers {
 public:
  cv::Mat acquire(cv::Size size, int type, std::size_t capacity) {
    std::lock_guard lock(mutex_);
    std::size_t free_index = buffers_.size();
    for (std::size_t i = 0; i < buffers_.size(); ++i) {
      const cv::Mat& buffer = buffers_[i];
      if (buffer.u->refcount != 1) continue;
      if (buffer.size() == size && buffer.type() == type) return buffer;
      free_index = i;
    }
    cv::Mat fresh(size, type);
    if (buffers_.size() < capacity) {
      buffers_.push_back(fresh);
    } else if (free_index < buffers_.size()) {
      buffers_[free_index] = fresh;  // drops a free buffer of another shape
    }
    return fresh;
  }

 private:
  std::mutex mutex_;
  std::vector<cv::Mat> buffers_;
};

Pipeline::Pipeline() : buffers_(std::make_shared<PipelineBuffers>()) {}
Pipeline::Pipeline(std::vector<PipelineStep> steps_to_run) : Pipeline() {
  steps = std::move(steps_to_run);
}

// ---------------------------------------------------------------------------------------------

const std::vector<OpInfo>& pipelineOps() {
  static const std::vector<OpInfo> infos = [] {
    std::vector<OpInfo> result;
    for (const OpDef& op : opDefs()) result.push_back(op.info);
    return result;
  }();
  return infos;
}

const OpInfo* findPipelineOp(std::string_view name) {
  const OpDef* op = findOpDef(name);
  return op == nullptr ? nullptr : &pipelineOps()[static_cast<std::size_t>(op - opDefs().data())];
}

bool opNeedsGrey(std::string_view name) {
  const OpDef* op = findOpDef(name);
  return op != nullptr && op->info.needs_grey;
}

double PipelineStep::param(std::string_view name) const {
  const OpDef* def = findOpDef(op);
  SP_CHECK(def != nullptr, "unknown op '", op, "'");
  for (const OpParameter& p : def->info.parameters) {
    if (p.name == name) {
      const auto it = params.find(p.name);
      return it == params.end() ? p.default_value : it->second;
    }
  }
  SP_CHECK(false, "op ", op, " has no parameter '", name, "'");
  return 0.0;
}

Status Pipeline::validate() const {
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (Status status = validateStep(steps[i], i); !status) return status;
  }
  return Status::ok();
}

Result<cv::Mat> Pipeline::prepareInput(const cv::Mat& input) {
  if (input.empty()) return Status::error("the image is empty");
  const int channels = input.channels();
  if (channels != 1 && channels != 3 && channels != 4) {
    return Status::error(detail::concat("images with ", channels, " channels are not supported (1, 3 or 4)"));
  }
  cv::Mat eight_bit;
  if (input.depth() == CV_8U) {
    eight_bit = input;
  } else if (input.depth() == CV_16U) {
    input.convertTo(eight_bit, CV_8U, 1.0 / 256.0);
  } else {
    return Status::error(
        "only 8- and 16-bit images are supported (this one has " +
        std::string(input.depth() == CV_32F || input.depth() == CV_64F ? "floating-point" : "another type of") +
        " pixels)");
  }
  if (channels == 4) {
    cv::Mat bgr;
    cv::cvtColor(eight_bit, bgr, cv::COLOR_BGRA2BGR);
    return bgr;
  }
  return eight_bit;
}

Result<cv::Mat> Pipeline::runStep(std::size_t index, const cv::Mat& previous, const RunOptions& options) const {
  SP_CHECK_LT(index, steps.size());
  if (Status status = validateStep(steps[index], index); !status) return status;
  const OpDef& op = *findOpDef(steps[index].op);
  const StepContext context{*this, steps[index], index, options};
  Result<cv::Mat> in = convertForOp(op, previous);
  if (!in) return context.error("input: " + in.message());
  // Two sets of outputs (the caller's previous run and this one), plus slack.
  cv::Mat out;
  if (buffers_) out = buffers_->acquire(in->size(), outputType(op, *in), 2 * (steps.size() + 1) + 2);
  try {
    if (Status status = op.run(context, *in, out); !status) return status;
  } catch (const cv::Exception& e) {
    return context.error(std::string("OpenCV failed: ") + e.what());
  }
  return out;
}

Result<std::vector<cv::Mat>> Pipeline::run(const cv::Mat& input, const RunOptions& options) const {
  if (Status status = validate(); !status) return status;
  Result<cv::Mat> prepared = prepareInput(input);
  if (!prepared) return Status::error("input image: " + prepared.message());
  std::vector<cv::Mat> outputs;
  outputs.reserve(steps.size() + 1);
  outputs.push_back(std::move(*prepared));
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (options.cancel != nullptr && options.cancel->load(std::memory_order_relaxed)) {
      return Status::error(detail::concat("cancelled before step ", i + 1, " (", steps[i].op, ") of ", steps.size()));
    }
    Result<cv::Mat> out = runStep(i, outputs.back(), options);
    if (!out) return out.status();
    outputs.push_back(std::move(*out));
    if (options.progress) options.progress(i + 1, steps.size());
  }
  return outputs;
}

std::string Pipeline::toYaml() const {
  std::ostringstream text;
  text << "%YAML:1.0\n---\n# SeamPilot image processing pipeline (docs/pipeline.md)\n";
  if (steps.empty()) {
    text << "steps: []\n";
    return text.str();
  }
  text << "steps:\n";
  for (const PipelineStep& step : steps) {
    text << "  - { op: " << step.op;
    const OpDef* op = findOpDef(step.op);
    if (op != nullptr) {
      for (const OpParameter& p : op->info.parameters) {
        if (auto it = step.params.find(p.name); it != step.params.end()) {
          text << ", " << p.name << ": " << formatValue(it->second);
        }
      }
    }
    if (!step.image_param.empty()) text << ", image: " << quoteYaml(step.image_param);
    text << " }\n";
  }
  return text.str();
}

Status Pipeline::save(const std::filesystem::path& file) const {
  if (Status status = validate(); !status) return Status::error(file.string() + ": not saved: " + status.message());
  Pipeline written = *this;
  std::error_code error;
  const std::filesystem::path target_folder = std::filesystem::absolute(file, error).parent_path().lexically_normal();
  for (PipelineStep& step : written.steps) {
    const std::filesystem::path image(step.image_param);
    if (step.image_param.empty() || image.is_absolute()) continue;
    const std::filesystem::path resolved =
        std::filesystem::absolute(resolveImage(*this, step.image_param), error).lexically_normal();
    if (error) continue;
    const std::filesystem::path relative = resolved.lexically_relative(target_folder);
    step.image_param = relative.empty() ? resolved.string() : relative.string();
  }
  return writeTextFileAtomically(file, written.toYaml());
}

Result<Pipeline> Pipeline::load(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code error;
  if (!std::filesystem::exists(file, error)) return Status::error(name + ": no such file");
  if (std::filesystem::is_directory(file, error)) return Status::error(name + ": is a folder, not a pipeline file");
  std::ifstream in(file, std::ios::binary);
  if (!in) return Status::error(name + ": cannot open for reading");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::error(name + ": read failed");
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    return Status::error(name + ": empty file (expected 'steps:' and a list of steps)");
  }
  // OpenCV 4.6 refuses YAML without a "%YAML" directive; the format has none.
  text = stripComments(text);
  // Input that hangs OpenCV 4.6's parser is refused first (yaml_io.h).
  if (const std::string problem = yamlTextProblem(text); !problem.empty()) {
    return Status::error(name + ": not valid YAML: " + problem);
  }
  int line_offset = 0;
  if (text.rfind("%YAML", 0) != 0) {
    text.insert(0, "%YAML:1.0\n");
    line_offset = 1;
  }
  Result<Pipeline> pipeline = Status::error(name + ": not read");
  try {
    cv::FileStorage storage(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!storage.isOpened()) return Status::error(name + ": not valid YAML");
    pipeline = parsePipeline(storage, name);
  } catch (const cv::Exception& e) {
    return Status::error(name + ": not valid YAML: " + describeParseError(e, line_offset));
  } catch (const std::exception& e) {
    // OpenCV's parser also lets std::length_error out of some corrupt files (fuzz finding).
    return Status::error(name + ": not valid YAML (" + e.what() + ")");
  }
  if (!pipeline) return pipeline;
  if (Status status = pipeline->validate(); !status) return Status::error(name + ": " + status.message());
  pipeline->base_directory = file.parent_path();
  return pipeline;
}

bool isBinaryImage(const cv::Mat& image) {
  if (image.empty() || image.type() != CV_8UC1) return false;
  for (int y = 0; y < image.rows; ++y) {
    const std::uint8_t* row = image.ptr<std::uint8_t>(y);
    // v + 1 (mod 256) is 1 or 0 exactly for v = 0 or 255: byte arithmetic the compiler
    // vectorizes.
    std::uint8_t other = 0;
    for (int x = 0; x < image.cols; ++x) other |= static_cast<std::uint8_t>(row[x] + 1) & 0xFE;
    if (other != 0) return false;
  }
  return true;
}

std::array<int, 256> greyHistogram(const cv::Mat& image) {
  std::array<int, 256> histogram{};
  Result<cv::Mat> prepared = Pipeline::prepareInput(image);
  if (!prepared) return histogram;
  cv::Mat grey = *prepared;
  if (grey.channels() == 3) cv::cvtColor(*prepared, grey, cv::COLOR_BGR2GRAY);
  std::array<std::array<int, 256>, 4> partial{};  // four counters: no store-to-load stalls on runs
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(y);
    int x = 0;
    for (; x + 4 <= grey.cols; x += 4) {
      ++partial[0][row[x]];
      ++partial[1][row[x + 1]];
      ++partial[2][row[x + 2]];
      ++partial[3][row[x + 3]];
    }
    for (; x < grey.cols; ++x) ++partial[0][row[x]];
  }
  for (std::size_t i = 0; i < 256; ++i) histogram[i] = partial[0][i] + partial[1][i] + partial[2][i] + partial[3][i];
  return histogram;
}

}  // namespace seampilot
