// Recorded byte streams (tests/data/robot/*.hex): the note's DDCMP vectors, and both
// directions of a complete session (start-up, pose read-back, a short ALTER jog, stop)
// recorded from the in-process simulator in simulated time. Decoding them must give the
// expected messages, and a fresh recording must reproduce them byte for byte, so any
// change of the wire format shows up here. Regenerate deliberately with
//   SEAMPILOT_REGENERATE_ROBOT_DATA=1 robot_tests --gtest_filter='RecordedStream*'
// These are SeamPilot's own streams (project-defined ALTER payload), not a controller trace.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "seampilot/core/atomic_file.h"
#include "seampilot/robot/alter_client.h"
#include "seampilot/robot/ddcmp.h"
#include "seampilot/robot/puma_simulator.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;

std::filesystem::path dataDir() {
  return test::sourceDir() / "tests" / "data" / "robot";
}

// Hex bytes, whitespace separated, '#' comments.
Bytes readHex(const std::filesystem::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  Bytes bytes;
  std::string line;
  while (std::getline(in, line)) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    for (std::string token; fields >> token;)
      bytes.push_back(static_cast<std::uint8_t>(std::stoul(token, nullptr, 16)));
  }
  return bytes;
}

std::string toHex(const std::vector<Bytes>& chunks, const std::string& header) {
  std::ostringstream out;
  out << header;
  char text[4];
  for (const Bytes& chunk : chunks) {
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      std::snprintf(text, sizeof(text), "%02X", chunk[i]);
      out << text << ((i + 1) % 32 == 0 || i + 1 == chunk.size() ? "\n" : " ");
    }
  }
  return out.str();
}

Bytes concatenate(const std::vector<Bytes>& chunks) {
  Bytes all;
  for (const Bytes& chunk : chunks) all.insert(all.end(), chunk.begin(), chunk.end());
  return all;
}

// The host's line, recording both directions (one chunk per read/write call).
class RecordingTransport final : public Transport {
 public:
  explicit RecordingTransport(Transport& inner) : inner_(inner) {}
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Duration timeout) override {
    auto got = inner_.read(buffer, timeout);
    if (got && *got > 0) received.emplace_back(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(*got));
    return got;
  }
  Status write(std::span<const std::uint8_t> bytes, Duration timeout) override {
    sent.emplace_back(bytes.begin(), bytes.end());
    return inner_.write(bytes, timeout);
  }
  [[nodiscard]] std::string name() const override { return "recording " + inner_.name(); }
  std::vector<Bytes> sent;
  std::vector<Bytes> received;

 private:
  Transport& inner_;
};

struct Recording {
  std::vector<Bytes> host_to_controller;
  std::vector<Bytes> controller_to_host;
};

Recording recordSession() {
  InProcessRobot robot(SimulatorOptions{}, true);
  RecordingTransport line(robot.hostTransport());
  AlterClient client(line, robot.clock(), SessionOptions{});
  client.setIdle(robot.idle());
  EXPECT_TRUE(client.connect());
  EXPECT_TRUE(client.readStatus());
  Correction step;
  step.translation = {3, 0, 0};
  auto jog = jogTrajectory(robot.simulator().pose(), AlterFrame::kWorld, step, MotionLimits{});
  EXPECT_TRUE(jog);
  TrajectoryStreamer streamer(*jog, 28ms);
  auto report = client.stream(streamer);
  EXPECT_TRUE(report) << report.message();
  return {line.sent, line.received};
}

struct Decoded {
  std::vector<ddcmp::ControlMessage> control;
  std::vector<Bytes> payloads;
  int errors = 0;
};

Decoded decodeStream(const Bytes& bytes) {
  ddcmp::Decoder decoder;
  decoder.feed(bytes);
  Decoded decoded;
  while (auto event = decoder.next()) {
    if (event->kind == ddcmp::DecodeEvent::Kind::kControl) {
      decoded.control.push_back(event->control);
    } else if (event->kind == ddcmp::DecodeEvent::Kind::kData) {
      decoded.payloads.push_back(event->data.payload);
    } else {
      ++decoded.errors;
    }
  }
  return decoded;
}

TEST(RecordedStream, NoteVectorsDecode) {
  const Bytes bytes = readHex(dataDir() / "note_vectors.hex");
  ASSERT_EQ(bytes.size(), 27u);
  const Decoded decoded = decodeStream(bytes);
  ASSERT_EQ(decoded.control.size(), 3u);
  EXPECT_EQ(decoded.control[0], ddcmp::makeStrt());
  EXPECT_EQ(decoded.control[1], ddcmp::makeStack());
  EXPECT_EQ(decoded.control[2], ddcmp::makeAck(1));
  EXPECT_EQ(decoded.errors, 0);
}

TEST(RecordedStream, SessionIsReproducedByteForByte) {
  const Recording recording = recordSession();
  const std::string header =
      "# SeamPilot ALTER session recorded from the in-process simulator (simulated time): DDCMP start-up,\n"
      "# POSE_REQUEST/STATUS, ALTER_START, a 3 mm world jog (one CORRECTION per CYCLE), ALTER_STOP.\n"
      "# Project-defined ALTER payload (docs/alter-protocol.md), not a real controller trace.\n";
  const std::string host_text = toHex(recording.host_to_controller, header + "# direction: host -> controller\n");
  const std::string controller_text = toHex(recording.controller_to_host, header + "# direction: controller -> host\n");
  const auto host_path = dataDir() / "session_host_to_controller.hex";
  const auto controller_path = dataDir() / "session_controller_to_host.hex";
  if (std::getenv("SEAMPILOT_REGENERATE_ROBOT_DATA")) {
    ASSERT_TRUE(writeTextFileAtomically(host_path, host_text));
    ASSERT_TRUE(writeTextFileAtomically(controller_path, controller_text));
  }
  EXPECT_EQ(concatenate(recording.host_to_controller), readHex(host_path)) << "host stream changed: " << host_path;
  EXPECT_EQ(concatenate(recording.controller_to_host), readHex(controller_path))
      << "controller stream changed: " << controller_path;
}

TEST(RecordedStream, RecordedSessionDecodesToTheExpectedMessages) {
  const auto codec = makeProjectAlterCodec();
  // Host -> controller: STRT first, then POSE_REQUEST, ALTER_START, CORRECTIONs, ALTER_STOP.
  const Decoded host = decodeStream(readHex(dataDir() / "session_host_to_controller.hex"));
  EXPECT_EQ(host.errors, 0);
  ASSERT_FALSE(host.control.empty());
  EXPECT_EQ(host.control.front(), ddcmp::makeStrt());
  ASSERT_GE(host.payloads.size(), 4u);
  EXPECT_TRUE(std::holds_alternative<PoseRequest>(*codec->decodeHost(host.payloads[0])));
  const auto start = codec->decodeHost(host.payloads[1]);
  ASSERT_TRUE(start);
  EXPECT_EQ(std::get<AlterStart>(*start).cycle_period, 28ms);
  double total_dx = 0;
  for (std::size_t i = 2; i + 1 < host.payloads.size(); ++i) {
    auto message = codec->decodeHost(host.payloads[i]);
    ASSERT_TRUE(message) << message.message();
    const auto& correction = std::get<ReceivedCorrection>(*message);
    EXPECT_EQ(correction.cycle, i - 2);
    total_dx += correction.correction.translation.x();
  }
  EXPECT_NEAR(total_dx, 3.0, 1e-3);
  EXPECT_TRUE(std::holds_alternative<AlterStop>(*codec->decodeHost(host.payloads.back())));

  // Controller -> host: STATUS (idle), STATUS (altering), CYCLE 0.., STATUS (idle).
  const Decoded controller = decodeStream(readHex(dataDir() / "session_controller_to_host.hex"));
  EXPECT_EQ(controller.errors, 0);
  ASSERT_GE(controller.payloads.size(), 4u);
  const auto first = codec->decodeController(controller.payloads[0]);
  ASSERT_TRUE(first);
  EXPECT_EQ(std::get<StatusMessage>(*first).state, ControllerState::kIdle);
  EXPECT_EQ(std::get<StatusMessage>(*codec->decodeController(controller.payloads[1])).state,
            ControllerState::kAltering);
  std::uint32_t expected_cycle = 0;
  for (std::size_t i = 2; i + 1 < controller.payloads.size(); ++i) {
    auto message = codec->decodeController(controller.payloads[i]);
    ASSERT_TRUE(message) << message.message();
    EXPECT_EQ(std::get<CycleMessage>(*message).cycle, expected_cycle++);
  }
  const auto last = codec->decodeController(controller.payloads.back());
  EXPECT_EQ(std::get<StatusMessage>(*last).state, ControllerState::kIdle);
  EXPECT_EQ(host.payloads.size() - 3, expected_cycle);  // one correction per cycle
}

TEST(RecordedStream, GarbageAndDamageInTheRecordingAreSurvived) {
  Bytes bytes = readHex(dataDir() / "session_controller_to_host.hex");
  const std::size_t clean_payloads = decodeStream(bytes).payloads.size();
  // Line noise at the start, a burst in the middle, and one damaged byte in a frame.
  Bytes noisy = {0x00, 0x13, 0x81, 0x7F, 0x05, 0x05};
  noisy.insert(noisy.end(), bytes.begin(), bytes.begin() + 200);
  noisy.insert(noisy.end(), {0x81, 0x20, 0x00, 0x90, 0x11});
  noisy.insert(noisy.end(), bytes.begin() + 200, bytes.end());
  noisy[noisy.size() - 20] ^= 0x08;
  const Decoded decoded = decodeStream(noisy);
  EXPECT_GT(decoded.errors, 0);
  // At most the frame split by the burst and the damaged one are lost.
  EXPECT_GE(decoded.payloads.size() + 2, clean_payloads);
}

}  // namespace
}  // namespace seampilot::robot
