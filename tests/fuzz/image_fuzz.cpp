// Image loading into the pipeline: readWorkflowImage (readImageFile's format check, cv::imread
// and Pipeline::prepareInput, what `path` and the GUI use) on arbitrary bytes, then a short
// pipeline run (config/pipelines/default.yml plus a grey step) on what comes out.
// OPENCV_IO_MAX_IMAGE_PIXELS keeps huge headers from eating the fuzzer's memory. (Until
// session 4 this also fed the raw bytes to cv::imdecode, a path the application does not use;
// it found an assert in GDCM's DICOM reader, which readImageFile never reaches:
// tests/fuzz/regressions/image/gdcm_assert_via_imdecode.)
#include <cstdlib>

#include "fuzz_support.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/workflow.h"

using namespace seampilot;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "1048576", 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Pipeline pipeline = [] {
    auto loaded = Pipeline::load(SEAMPILOT_SOURCE_DIR "/config/pipelines/default.yml");
    if (!loaded) fuzz::fail(loaded.message());
    loaded->steps.insert(loaded->steps.begin(), PipelineStep{"grayscale", {}, {}});
    return *loaded;
  }();
  const auto file = fuzz::writeInput("image", fuzz::asText(data, size));
  auto image = readWorkflowImage(file, "fuzz");
  if (image) {
    if (image->depth() != CV_8U || (image->channels() != 1 && image->channels() != 3))
      fuzz::fail("prepared image is not 8-bit with 1 or 3 channels");
    if (image->total() <= 256 * 256) {
      auto outputs = pipeline.run(*image);
      if (outputs && !isBinaryImage(outputs->back())) fuzz::fail("default pipeline output is not binary");
    }
  }
  return 0;
}
