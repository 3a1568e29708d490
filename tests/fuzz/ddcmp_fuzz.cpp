// DDCMP: the streaming decoder and the link state machine fed arbitrary line bytes, in chunks
// whose sizes come from the input. Invariants: decoded payloads respect the receiver's limit
// and the count field; the decoder never holds more than it was fed; re-encoding a decoded
// message and decoding it again gives the same message.
#include <algorithm>
#include <span>

#include "fuzz_support.h"
#include "seampilot/robot/ddcmp.h"
#include "seampilot/robot/ddcmp_link.h"

using namespace seampilot::robot;
using namespace seampilot::robot::ddcmp;

namespace {

void checkRoundTrip(const DecodeEvent& event) {
  Decoder again(kMaxCount);
  Bytes encoded;
  if (event.kind == DecodeEvent::Kind::kControl) {
    encode(event.control, encoded);
  } else if (event.kind == DecodeEvent::Kind::kData) {
    encode(event.data, encoded);
  } else {
    return;
  }
  again.feed(encoded);
  auto decoded = again.next();
  if (!decoded || decoded->kind != event.kind) seampilot::fuzz::fail("re-encoded message does not decode");
  if (event.kind == DecodeEvent::Kind::kControl && !(decoded->control == event.control))
    seampilot::fuzz::fail("control message changed in a round trip");
  if (event.kind == DecodeEvent::Kind::kData && !(decoded->data == event.data))
    seampilot::fuzz::fail("data message changed in a round trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t max_payload = 1 + data[0] % 64 * 8;  // 1..505
  std::span<const std::uint8_t> stream(data + 1, size - 1);

  Decoder decoder(max_payload);
  std::size_t fed = 0, chunk = 1;
  for (std::size_t offset = 0; offset < stream.size(); offset += chunk) {
    chunk = std::min<std::size_t>(1 + stream[offset] % 17, stream.size() - offset);
    decoder.feed(stream.subspan(offset, chunk));
    fed += chunk;
    if (decoder.buffered() > fed) seampilot::fuzz::fail("decoder buffers more than it was fed");
    while (auto event = decoder.next()) {
      if (event->kind == DecodeEvent::Kind::kData) {
        if (event->data.payload.empty() || event->data.payload.size() > max_payload)
          seampilot::fuzz::fail("payload size outside 1..max_payload");
      }
      checkRoundTrip(*event);
    }
  }

  // The link: started, fed the same bytes with time advancing, timers fired, output taken.
  Link link;
  TimePoint now{};
  link.start(now);
  for (std::size_t offset = 0; offset < stream.size(); offset += chunk) {
    chunk = std::min<std::size_t>(1 + stream[offset] % 23, stream.size() - offset);
    link.receive(stream.subspan(offset, chunk), now);
    now += std::chrono::milliseconds(stream[offset] % 5 * 700);
    link.tick(now);
    (void)link.takeOutput();
    while (auto message = link.takeMessage()) {
      if (message->empty() || message->size() > link.options().max_message)
        seampilot::fuzz::fail("link delivered a payload outside 1..max_message");
    }
    if (link.isRunning() && link.unacknowledged() > link.options().buffers)
      seampilot::fuzz::fail("more messages in flight than buffers");
    if (link.isRunning() && (stream[offset] & 3) == 0) (void)link.send(Bytes(1 + stream[offset] % 40, 0x55), now);
  }
  return 0;
}
