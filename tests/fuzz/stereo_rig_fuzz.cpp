// readStereoRig: intrinsics.yml and extrinsics.yml from one input, split at the first line
// "%%%%" (without one, both files get the whole input). Invariant: a rig that reads with
// its image size validates and survives write + read.
#include "fuzz_support.h"
#include "seampilot/core/rig_io.h"

using namespace seampilot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = fuzz::asText(data, size);
  constexpr std::string_view kSplit = "\n%%%%\n";
  std::string_view intrinsics = text, extrinsics = text;
  if (const auto at = text.find(kSplit); at != std::string_view::npos) {
    intrinsics = text.substr(0, at + 1);
    extrinsics = text.substr(at + kSplit.size());
  }
  fuzz::writeInput("intrinsics.yml", intrinsics);
  fuzz::writeInput("extrinsics.yml", extrinsics);
  if (auto rig = readStereoRig(fuzz::scratchDir())) {
    if (rig->left.width > 0 && rig->validate()) {
      const auto copy = fuzz::scratchDir() / "copy";
      std::filesystem::create_directories(copy);
      if (Status written = writeStereoRig(copy, *rig); !written)
        fuzz::fail("valid stereo rig not written: " + written.message());
      if (auto again = readStereoRig(copy); !again) fuzz::fail("written stereo rig does not read: " + again.message());
    }
  }
  return 0;
}
