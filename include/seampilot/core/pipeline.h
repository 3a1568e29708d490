// The image processing pipeline (seed 000 §3 steps 3-4, "Combine Oper."): an ordered list of
// operations with parameters, run step by step or all at once, each step's output kept for
// display, saved as pipeline.yml. OpenCV does the pixel work. docs/pipeline.md lists every op,
// its parameters, defaults and output type.
//
// Image model: every step's output is 8-bit, one channel (grey, binary 0/255 or an edge
// magnitude) or three (BGR). Ops that need grey convert a colour input themselves
// (opNeedsGrey()). The correspondence needs a BINARY edge image (0/255, edges = 255) at the
// end: threshold, otsu, adaptive, canny, log and thin make one; roberts, sobel, prewitt and
// laplacian do when their T > 0 or when their input is binary (unscaled kernels saturate), and
// the morphology ops keep a binary image binary. isBinaryImage() checks a result.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "seampilot/core/error.h"

namespace seampilot {

// One parameter of an op, as the GUI shows it and docs/pipeline.md lists it.
struct OpParameter {
  std::string name;
  double default_value = 0.0;
  std::string description;  // includes the allowed values
};

struct OpInfo {
  std::string name;
  std::vector<OpParameter> parameters;  // in the order files are written
  bool needs_grey = false;              // a colour input is converted to grey first
  bool takes_image = false;             // subtract: PipelineStep::image_param names a file
  std::string output;                   // what the output holds, e.g. "binary 0/255"
  std::string summary;
};

// Every op, in menu order.
const std::vector<OpInfo>& pipelineOps();
// nullptr when `name` is not an op.
const OpInfo* findPipelineOp(std::string_view name);

struct PipelineStep {
  std::string op;
  std::map<std::string, double> params;  // only the ones set; the others take their defaults
  std::string image_param;               // subtract: the image file (relative paths: see Pipeline)

  // The value of `name`: the one set, else the op's default. Throws ContractError when the op
  // is unknown or has no such parameter.
  [[nodiscard]] double param(std::string_view name) const;

  bool operator==(const PipelineStep&) const = default;
};

struct RunOptions {
  // Checked before each step; when it becomes true the run stops with an error "cancelled ...".
  const std::atomic<bool>* cancel = nullptr;
  // Called after each step with (steps done, step count), on the thread that runs.
  std::function<void(std::size_t step, std::size_t count)> progress;
  // Images for subtract steps already in memory (e.g. a captured reference frame), by the
  // step's image_param; names not found here are read from disk.
  std::map<std::string, cv::Mat> images;
};

class PipelineBuffers;

class Pipeline {
 public:
  Pipeline();
  explicit Pipeline(std::vector<PipelineStep> steps_to_run);

  std::vector<PipelineStep> steps;
  // Relative subtract images are read from here (load() sets it to the file's folder; empty:
  // the working directory).
  std::filesystem::path base_directory;

  // Reads pipeline.yml (docs/pipeline.md), with or without a "%YAML:1.0" header. Errors name
  // the file and, for a step, its 1-based index, op and key; the steps are validated.
  static Result<Pipeline> load(const std::filesystem::path& file);
  // Writes the flow-mapping format load() reads, atomically. Refuses an invalid pipeline.
  // Relative subtract images are rewritten relative to the new file's folder.
  [[nodiscard]] Status save(const std::filesystem::path& file) const;
  // The YAML text save() writes (relative image paths as they are).
  [[nodiscard]] std::string toYaml() const;

  // Unknown op or bad parameter: "step 2 (median): ksize = 4 must be odd and >= 3".
  [[nodiscard]] Status validate() const;

  // Runs every step. outputs[0] is the input as 8-bit 1 or 3 channels (sharing the input's
  // pixels when it already is), outputs[k] the output of step k (1-based); an output may share
  // its input's pixels when the op changes nothing (grayscale of grey). Validates first.
  // Outputs are never written again once returned: keep them as long as needed.
  [[nodiscard]] Result<std::vector<cv::Mat>> run(const cv::Mat& input, const RunOptions& options = {}) const;
  // Runs steps[index] (0-based) alone on `previous` (normally outputs[index]), returning
  // outputs[index + 1]. Throws ContractError when index >= steps.size().
  [[nodiscard]] Result<cv::Mat> runStep(std::size_t index, const cv::Mat& previous,
                                        const RunOptions& options = {}) const;

  // Any image to what outputs[0] holds: 8-bit with 1 or 3 channels. 16-bit is scaled by
  // 1/256, BGRA loses alpha; empty, float and 2-channel images are errors.
  static Result<cv::Mat> prepareInput(const cv::Mat& input);

  bool operator==(const Pipeline& other) const { return steps == other.steps; }

 private:
  // Output buffers recycled from run to run once the caller no longer holds them (a fresh
  // 512x512 buffer costs more in page faults than a 3x3 filter). Shared by copies; thread-safe.
  std::shared_ptr<PipelineBuffers> buffers_;
};

// True when the op converts a colour input to grey before working (unknown op: false).
bool opNeedsGrey(std::string_view op);

// CV_8UC1 holding only 0 and 255: what the seam picking and the correspondence take.
bool isBinaryImage(const cv::Mat& image);

// Histogram of the grey version of `image` (any type prepareInput() takes; colour -> grey by
// cv::COLOR_BGR2GRAY), for the histogram dock. An empty image gives all zeros.
std::array<int, 256> greyHistogram(const cv::Mat& image);

// Zhang-Suen thinning of a binary CV_8UC1 image (non-zero = foreground) to a 1 px
// 8-connected skeleton (0/255); pixels on the border thin too. Pixel for pixel what
// cv::ximgproc::thinning(THINNING_ZHANGSUEN) gives inside the image, much faster: only
// contour pixels are visited.
void zhangSuenThin(const cv::Mat& binary, cv::Mat& out);

}  // namespace seampilot
