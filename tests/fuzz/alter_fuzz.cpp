// ALTER payloads (docs/alter-protocol.md): both directions of the project codec decoding
// arbitrary bytes. Invariants: a decoded correction or pose is finite, and a decoded
// controller message re-encodes to bytes that decode again.
#include <cmath>

#include "fuzz_support.h"
#include "seampilot/robot/alter_protocol.h"

using namespace seampilot::robot;

namespace {

bool finitePose(const seampilot::Isometry3& pose) {
  return pose.matrix().allFinite();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::unique_ptr<AlterCodec> codec = makeProjectAlterCodec();
  std::span<const std::uint8_t> bytes(data, size);

  if (auto host = codec->decodeHost(bytes)) {
    if (const auto* correction = std::get_if<ReceivedCorrection>(&*host)) {
      const Correction& c = correction->correction;
      if (!c.translation.allFinite() || !c.rotation.allFinite())
        seampilot::fuzz::fail("decoded correction is not finite");
    }
  }
  if (auto controller = codec->decodeController(bytes)) {
    std::visit(
        [](const auto& message) {
          if (!finitePose(message.world_from_flange)) seampilot::fuzz::fail("decoded pose is not finite");
        },
        *controller);
    const Bytes again = codec->encode(*controller);
    if (!codec->decodeController(again)) seampilot::fuzz::fail("re-encoded controller message does not decode");
  }
  return 0;
}
