// PUMA link codec throughput (issue 5 §8): CRC-16/ARC, DDCMP framing (encode, and the
// streaming decoder with its CRC checks), and the project-defined ALTER payload codec.
// Bytes/s counts the bytes on the line (DDCMP) or in the payload (ALTER).
#include <benchmark/benchmark.h>

#include <numeric>

#include "seampilot/robot/alter_protocol.h"
#include "seampilot/robot/crc16.h"
#include "seampilot/robot/ddcmp.h"
#include "seampilot/robot/safety.h"

namespace seampilot::robot {
namespace {

Bytes pattern(std::size_t size) {
  Bytes bytes(size);
  std::iota(bytes.begin(), bytes.end(), std::uint8_t{7});
  return bytes;
}

void BM_Crc16Arc(benchmark::State& state) {
  const Bytes bytes = pattern(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(crc16Arc(bytes));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_Crc16Arc)->Arg(31)->Arg(512);

// One data message (header + CRC, payload + CRC, fill): the size of a CORRECTION (31 B) and
// the largest message (512 B).
void BM_DdcmpEncodeData(benchmark::State& state) {
  ddcmp::DataMessage message;
  message.resp = 3;
  message.num = 4;
  message.payload = pattern(static_cast<std::size_t>(state.range(0)));
  Bytes out;
  out.reserve(1024);
  std::size_t line_bytes = 0;
  for (auto _ : state) {
    out.clear();
    ddcmp::encode(message, out);
    line_bytes += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(line_bytes));
}
BENCHMARK(BM_DdcmpEncodeData)->Arg(31)->Arg(512);

// The decoder over a stream of 64 data messages plus an ACK each (framing, both CRCs).
void BM_DdcmpDecodeStream(benchmark::State& state) {
  ddcmp::DataMessage message;
  message.payload = pattern(static_cast<std::size_t>(state.range(0)));
  Bytes stream;
  for (int i = 0; i < 64; ++i) {
    message.num = static_cast<std::uint8_t>(i + 1);
    ddcmp::encode(message, stream);
    ddcmp::encode(ddcmp::makeAck(static_cast<std::uint8_t>(i + 1)), stream);
  }
  std::size_t events = 0;
  for (auto _ : state) {
    ddcmp::Decoder decoder;
    decoder.feed(stream);
    while (auto event = decoder.next()) {
      ++events;
      benchmark::DoNotOptimize(event->kind);
    }
  }
  if (events != 128 * static_cast<std::size_t>(state.iterations())) state.SkipWithError("decoder lost messages");
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.counters["messages/s"] = benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DdcmpDecodeStream)->Arg(31)->Arg(512);

CheckedCorrection checkedCorrection() {
  SafetyEnvelope envelope(SafetyLimits{}, std::chrono::milliseconds(28));
  Correction correction;
  correction.translation = {1.2345, -0.5, 2.25};
  correction.rotation = {1e-3, -2e-3, 5e-4};
  const Isometry3 pose = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(750, 190, 14));
  auto checked = envelope.check(42, correction, AlterMode{}, pose, pose);
  if (!checked) std::abort();
  return *checked;
}

void BM_AlterEncodeCorrection(benchmark::State& state) {
  const auto codec = makeProjectAlterCodec();
  const HostMessage message = checkedCorrection();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const Bytes payload = codec->encode(message);
    bytes += payload.size();
    benchmark::DoNotOptimize(payload.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_AlterEncodeCorrection);

void BM_AlterDecodeCorrection(benchmark::State& state) {
  const auto codec = makeProjectAlterCodec();
  const Bytes payload = codec->encode(HostMessage(checkedCorrection()));
  for (auto _ : state) {
    auto decoded = codec->decodeHost(payload);
    benchmark::DoNotOptimize(decoded.isOk());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * payload.size()));
}
BENCHMARK(BM_AlterDecodeCorrection);

CycleMessage cycleMessage() {
  CycleMessage cycle;
  cycle.cycle = 1234;
  cycle.world_from_flange = makeIsometry(
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), Eigen::Vector3d(749, 190, 13));
  return cycle;
}

void BM_AlterEncodeCycle(benchmark::State& state) {
  const auto codec = makeProjectAlterCodec();
  const ControllerMessage message = cycleMessage();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const Bytes payload = codec->encode(message);
    bytes += payload.size();
    benchmark::DoNotOptimize(payload.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_AlterEncodeCycle);

void BM_AlterDecodeCycle(benchmark::State& state) {
  const auto codec = makeProjectAlterCodec();
  const Bytes payload = codec->encode(ControllerMessage(cycleMessage()));
  for (auto _ : state) {
    auto decoded = codec->decodeController(payload);
    benchmark::DoNotOptimize(decoded.isOk());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * payload.size()));
}
BENCHMARK(BM_AlterDecodeCycle);

// One whole host cycle on the line: decode the controller's framed CYCLE, encode the
// CORRECTION payload and frame it (what the host does per 28 ms).
void BM_HostCycleCodec(benchmark::State& state) {
  const auto codec = makeProjectAlterCodec();
  ddcmp::DataMessage framed;
  framed.num = 1;
  framed.payload = codec->encode(ControllerMessage(cycleMessage()));
  const Bytes line = ddcmp::encode(framed);
  const HostMessage correction = checkedCorrection();
  Bytes out;
  out.reserve(128);
  for (auto _ : state) {
    ddcmp::Decoder decoder;
    decoder.feed(line);
    auto event = decoder.next();
    auto decoded = codec->decodeController(event->data.payload);
    benchmark::DoNotOptimize(decoded.isOk());
    ddcmp::DataMessage reply;
    reply.payload = codec->encode(correction);
    out.clear();
    ddcmp::encode(reply, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * (line.size() + out.size())));
}
BENCHMARK(BM_HostCycleCodec);

}  // namespace
}  // namespace seampilot::robot

BENCHMARK_MAIN();
