// Pipeline::load (pipeline.yml). Invariants: a pipeline that loads validates, its toYaml()
// loads back equal, and it runs on a small grey image (subtract images supplied in memory,
// so nothing named by the input is opened).
#include <opencv2/imgproc.hpp>

#include "fuzz_support.h"
#include "seampilot/core/pipeline.h"

using namespace seampilot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::writeInput("pipeline.yml", fuzz::asText(data, size));
  auto pipeline = Pipeline::load(file);
  if (!pipeline) return 0;
  if (Status valid = pipeline->validate(); !valid) fuzz::fail("loaded pipeline does not validate: " + valid.message());
  const auto copy = fuzz::writeInput("copy.yml", pipeline->toYaml());
  auto again = Pipeline::load(copy);
  if (!again) fuzz::fail("toYaml() does not load: " + again.message());
  if (!(*again == *pipeline)) fuzz::fail("pipeline changed in a toYaml() round trip");

  static const cv::Mat input = [] {
    cv::Mat image(24, 32, CV_8UC1);
    cv::randu(image, 0, 256);
    cv::rectangle(image, {8, 6}, {20, 16}, cv::Scalar(255), cv::FILLED);
    return image;
  }();
  if (pipeline->steps.size() > 12) return 0;
  RunOptions options;
  for (const PipelineStep& step : pipeline->steps) {
    if (!step.image_param.empty()) options.images[step.image_param] = input;
  }
  auto outputs = pipeline->run(input, options);
  if (outputs) {
    if (outputs->size() != pipeline->steps.size() + 1) fuzz::fail("run() gave the wrong number of outputs");
    for (const cv::Mat& output : *outputs) {
      if (output.depth() != CV_8U || (output.channels() != 1 && output.channels() != 3))
        fuzz::fail("a step output is not 8-bit with 1 or 3 channels");
    }
  }
  return 0;
}
