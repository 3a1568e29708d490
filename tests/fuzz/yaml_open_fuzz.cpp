// YamlReader::open on arbitrary bytes, from a file as every YAML loader reads (rig, stereo,
// hand-eye, flange, DLT layout, project): it must return, never hang or throw. Checks that
// the text pre-check (yaml_text_check.h) leaves OpenCV 4.6's parser nothing it hangs on.
// Corpus: the rig, stereo, DLT, project and pipeline corpora and regressions.
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "seampilot/core/yaml_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file =
      seampilot::fuzz::writeInput("input.yml", std::string_view(reinterpret_cast<const char*>(data), size));
  (void)seampilot::YamlReader::open(file);
  return 0;
}
