// The single-file rig loaders of rig_io.h on the same input: psvs.yml (readPsvsRig),
// handeye.yml (readHandEye) and flange.yml (readFlangePose). Invariants: a rig that reads is
// valid and survives write + read; transforms that read are rigid and finite.
#include "fuzz_support.h"
#include "seampilot/core/rig_io.h"

using namespace seampilot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::writeInput("rig.yml", fuzz::asText(data, size));
  if (auto rig = readPsvsRig(file)) {
    if (Status valid = rig->validate(); !valid) fuzz::fail("read PSVS rig does not validate: " + valid.message());
    const auto copy = fuzz::scratchDir() / "copy.yml";
    if (Status written = writePsvsRig(copy, *rig); !written)
      fuzz::fail("read PSVS rig not written: " + written.message());
    if (auto again = readPsvsRig(copy); !again) fuzz::fail("written PSVS rig does not read: " + again.message());
  }
  for (const auto& read : {&readHandEye, &readFlangePose}) {
    if (auto transform = read(file)) {
      if (!transform->matrix().allFinite() || !isRotation(transform->linear(), 1e-6))
        fuzz::fail("read transform is not rigid and finite");
    }
  }
  return 0;
}
