// readDltRigLayout (dlt_rig.yml). Invariant: a layout that reads validates and survives
// write + read with the same target count.
#include "fuzz_support.h"
#include "seampilot/core/dlt_rig.h"

using namespace seampilot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::writeInput("dlt_rig.yml", fuzz::asText(data, size));
  if (auto layout = readDltRigLayout(file)) {
    if (Status valid = layout->validate(); !valid) fuzz::fail("read layout does not validate: " + valid.message());
    const auto copy = fuzz::scratchDir() / "copy.yml";
    if (Status written = writeDltRigLayout(copy, *layout); !written)
      fuzz::fail("read layout not written: " + written.message());
    auto again = readDltRigLayout(copy);
    if (!again) fuzz::fail("written layout does not read: " + again.message());
    if (again->targets.size() != layout->targets.size()) fuzz::fail("target count changed in a round trip");
  }
  return 0;
}
