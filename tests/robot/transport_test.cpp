#include "seampilot/robot/transport.h"

#include <gtest/gtest.h>

#include <bit>
#include <filesystem>
#include <thread>

#include "seampilot/robot/mock_serial.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

using namespace std::chrono_literals;

Bytes readAll(Transport& transport, std::size_t limit = 1 << 20) {
  Bytes out;
  std::uint8_t buffer[256];
  while (out.size() < limit) {
    auto n = transport.read(buffer, 0ns);
    if (!n || *n == 0) break;
    out.insert(out.end(), buffer, buffer + *n);
  }
  return out;
}

Bytes randomBytes(std::size_t count) {
  Bytes bytes(count);
  for (auto& byte : bytes) byte = static_cast<std::uint8_t>(test::rng()() & 0xFF);
  return bytes;
}

TEST(MockSerial, CleanLineDeliversBothWays) {
  ManualClock clock;
  MockSerialPair pair(clock, 1);
  auto a = pair.takeA();
  auto b = pair.takeB();
  const Bytes sent = randomBytes(1000);
  ASSERT_TRUE(a->write(sent, 0ns));
  EXPECT_EQ(readAll(*b), sent);
  ASSERT_TRUE(b->write(Bytes{1, 2, 3}, 0ns));
  EXPECT_EQ(readAll(*a), (Bytes{1, 2, 3}));
  EXPECT_TRUE(readAll(*a).empty());
}

TEST(MockSerial, DelayIsSimulatedOnTheManualClock) {
  ManualClock clock;
  FaultConfig slow;
  slow.delay = 5ms;
  MockSerialPair pair(clock, 2, slow, {});
  auto a = pair.takeA();
  auto b = pair.takeB();
  ASSERT_TRUE(a->write(Bytes{7, 8}, 0ns));
  clock.advance(4999us);
  EXPECT_TRUE(readAll(*b).empty());
  clock.advance(1us);
  EXPECT_EQ(readAll(*b), (Bytes{7, 8}));
}

TEST(MockSerial, JitterKeepsByteOrder) {
  ManualClock clock;
  FaultConfig jittery;
  jittery.delay = 1ms;
  jittery.jitter = 3ms;
  MockSerialPair pair(clock, 3, jittery, {});
  auto a = pair.takeA();
  auto b = pair.takeB();
  const Bytes sent = randomBytes(200);
  for (std::uint8_t byte : sent) {
    ASSERT_TRUE(a->write(Bytes{byte}, 0ns));
    clock.advance(100us);
  }
  clock.advance(10ms);
  EXPECT_EQ(readAll(*b), sent);
}

TEST(MockSerial, DropRateMatchesWithinFiveSigma) {
  ManualClock clock;
  FaultConfig lossy;
  lossy.drop_rate = 0.1;
  MockSerialPair pair(clock, 4, lossy, {});
  auto a = pair.takeA();
  auto b = pair.takeB();
  constexpr int kBytes = 100000;
  ASSERT_TRUE(a->write(Bytes(kBytes, 0x55), 0ns));
  const auto received = readAll(*b);
  // Binomial(1e5, 0.1): sigma = 95.
  EXPECT_NEAR(static_cast<double>(kBytes - received.size()), 10000.0, 475.0);
  EXPECT_EQ(pair.countersAToB().bytes_dropped, kBytes - received.size());
}

TEST(MockSerial, BitErrorRateMatchesAndCountsEveryFlip) {
  ManualClock clock;
  FaultConfig noisy;
  noisy.bit_error_rate = 1e-3;
  MockSerialPair pair(clock, 5, noisy, {});
  auto a = pair.takeA();
  auto b = pair.takeB();
  const Bytes sent = randomBytes(100000);
  ASSERT_TRUE(a->write(sent, 0ns));
  const auto received = readAll(*b);
  ASSERT_EQ(received.size(), sent.size());
  std::uint64_t flipped = 0;
  for (std::size_t i = 0; i < sent.size(); ++i) flipped += std::popcount(static_cast<unsigned>(sent[i] ^ received[i]));
  EXPECT_EQ(flipped, pair.countersAToB().bits_flipped);
  // 8e5 bits at 1e-3: mean 800, sigma 28.
  EXPECT_NEAR(static_cast<double>(flipped), 800.0, 141.0);
}

TEST(MockSerial, DuplicatesRepeatTheByte) {
  ManualClock clock;
  FaultConfig echoing;
  echoing.duplicate_rate = 1.0;
  MockSerialPair pair(clock, 6, echoing, {});
  auto a = pair.takeA();
  auto b = pair.takeB();
  ASSERT_TRUE(a->write(Bytes{1, 2}, 0ns));
  EXPECT_EQ(readAll(*b), (Bytes{1, 1, 2, 2}));
}

TEST(MockSerial, SameSeedSameFaultsOtherSeedOtherFaults) {
  auto run = [](std::uint64_t seed) {
    ManualClock clock;
    FaultConfig noisy;
    noisy.bit_error_rate = 0.01;
    noisy.drop_rate = 0.01;
    MockSerialPair pair(clock, seed, noisy, {});
    auto a = pair.takeA();
    auto b = pair.takeB();
    EXPECT_TRUE(a->write(Bytes(5000, 0xA5), 0ns));
    return readAll(*b);
  };
  EXPECT_EQ(run(42), run(42));
  EXPECT_NE(run(42), run(43));
}

TEST(MockSerial, DisconnectAfterBytesFailsBothEnds) {
  ManualClock clock;
  FaultConfig dying;
  dying.disconnect_after_bytes = 10;
  MockSerialPair pair(clock, 7, dying, {});
  auto a = pair.takeA();
  auto b = pair.takeB();
  ASSERT_TRUE(a->write(Bytes(10, 1), 0ns));
  const Status failed = a->write(Bytes{2}, 0ns);
  ASSERT_FALSE(failed);
  EXPECT_NE(failed.message().find("disconnected after 10 bytes"), std::string::npos) << failed.message();
  std::uint8_t buffer[4];
  EXPECT_FALSE(b->read(buffer, 0ns));
  EXPECT_FALSE(b->write(Bytes{3}, 0ns));
  EXPECT_TRUE(pair.isDisconnected());
}

TEST(MockSerial, DisconnectOnDemand) {
  ManualClock clock;
  MockSerialPair pair(clock, 8);
  auto a = pair.takeA();
  auto b = pair.takeB();
  ASSERT_TRUE(a->write(Bytes{1}, 0ns));
  pair.disconnect();
  std::uint8_t buffer[4];
  auto read = b->read(buffer, 0ns);
  ASSERT_FALSE(read);
  EXPECT_NE(read.message().find("mock B: disconnected"), std::string::npos);
}

TEST(MockSerial, RealTimeReadWaitsForTimeoutAndWakesOnData) {
  SteadyClock clock;
  MockSerialPair pair(clock, 9);
  auto a = pair.takeA();
  auto b = pair.takeB();
  std::uint8_t buffer[8];
  const auto start = std::chrono::steady_clock::now();
  auto none = b->read(buffer, 20ms);
  ASSERT_TRUE(none);
  EXPECT_EQ(*none, 0u);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 20ms);
  std::thread writer([&] {
    std::this_thread::sleep_for(5ms);
    EXPECT_TRUE(a->write(Bytes{9}, 0ns));
  });
  const auto wait_start = std::chrono::steady_clock::now();
  auto got = b->read(buffer, 2s);
  writer.join();
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, 1u);
  EXPECT_LT(std::chrono::steady_clock::now() - wait_start, 1s);
}

TEST(MockSerial, BadFaultConfigIsRejected) {
  FaultConfig bad;
  bad.bit_error_rate = 1.5;
  EXPECT_FALSE(bad.check());
  EXPECT_NE(bad.check().message().find("bit error rate"), std::string::npos);
  FaultConfig negative;
  negative.delay = -1ms;
  EXPECT_FALSE(negative.check());
  EXPECT_THROW(FaultModel(bad, 1), ContractError);
  ManualClock clock;
  MockSerialPair pair(clock, 1);
  (void)pair.takeA();
  EXPECT_THROW((void)pair.takeA(), ContractError);
}

TEST(FaultInjectingTransport, AppliesOutgoingAndIncomingFaults) {
  ManualClock clock;
  MockSerialPair pair(clock, 10);
  auto a = pair.takeA();
  auto b = pair.takeB();
  FaultConfig drop_all;
  drop_all.drop_rate = 1.0;
  FaultConfig slow;
  slow.delay = 3ms;
  FaultInjectingTransport faulty(*a, clock, slow, drop_all, 11);
  ASSERT_TRUE(faulty.write(Bytes{1, 2, 3}, 0ns));
  EXPECT_TRUE(readAll(*b).empty());
  ASSERT_TRUE(b->write(Bytes{4, 5}, 0ns));
  EXPECT_TRUE(readAll(faulty).empty());  // arrived, held back by the delay
  clock.advance(3ms);
  EXPECT_EQ(readAll(faulty), (Bytes{4, 5}));
}

TEST(FaultInjectingTransport, DisconnectAfterBytes) {
  ManualClock clock;
  MockSerialPair pair(clock, 12);
  auto a = pair.takeA();
  auto b = pair.takeB();
  FaultConfig dying;
  dying.disconnect_after_bytes = 2;
  FaultInjectingTransport faulty(*a, clock, {}, dying, 13);
  EXPECT_FALSE(faulty.write(Bytes{1, 2, 3}, 0ns));
  EXPECT_EQ(readAll(*b), (Bytes{1, 2}));
  std::uint8_t buffer[4];
  EXPECT_FALSE(faulty.read(buffer, 0ns));
}

TEST(Pty, RawBinaryBothWaysWithoutEcho) {
  auto pair = PtyPair::create();
  ASSERT_TRUE(pair) << pair.message();
  EXPECT_EQ((*pair)->slavePath().rfind("/dev/pts/", 0), 0u);
  auto host = openSerialPort((*pair)->slavePath(), SerialSettings{});
  ASSERT_TRUE(host) << host.message();
  Bytes all(256);
  for (int i = 0; i < 256; ++i) all[i] = static_cast<std::uint8_t>(i);
  Transport& master = (*pair)->master();
  ASSERT_TRUE(master.write(all, 100ms));
  Bytes got;
  std::uint8_t buffer[512];
  while (got.size() < all.size()) {
    auto n = (*host)->read(buffer, 200ms);
    ASSERT_TRUE(n) << n.message();
    ASSERT_GT(*n, 0u) << "timed out after " << got.size() << " bytes";
    got.insert(got.end(), buffer, buffer + *n);
  }
  EXPECT_EQ(got, all);
  // Nothing echoed back to the master.
  auto echo = master.read(buffer, 20ms);
  ASSERT_TRUE(echo);
  EXPECT_EQ(*echo, 0u);
  ASSERT_TRUE((*host)->write(Bytes{0x05, 0xFF, 0x00, 0x11, 0x13, 0x0D}, 100ms));
  got.clear();
  while (got.size() < 6) {
    auto n = master.read(buffer, 200ms);
    ASSERT_TRUE(n && *n > 0);
    got.insert(got.end(), buffer, buffer + *n);
  }
  EXPECT_EQ(got, (Bytes{0x05, 0xFF, 0x00, 0x11, 0x13, 0x0D}));
}

TEST(Pty, ReadTimesOutWithoutData) {
  auto pair = PtyPair::create();
  ASSERT_TRUE(pair);
  std::uint8_t buffer[4];
  const auto start = std::chrono::steady_clock::now();
  auto n = (*pair)->master().read(buffer, 5ms);
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, 0u);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 5ms);
}

TEST(SerialPort, ErrorsNameThePortAndSetting) {
  auto missing = openSerialPort("/dev/seampilot-no-such-port", SerialSettings{});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("/dev/seampilot-no-such-port"), std::string::npos);

  SerialSettings bad_bits;
  bad_bits.data_bits = 9;
  auto bits = openSerialPort("/dev/null", bad_bits);
  ASSERT_FALSE(bits);
  EXPECT_NE(bits.message().find("data bits must be 5..8, got 9"), std::string::npos) << bits.message();

  SerialSettings bad_stop;
  bad_stop.stop_bits = 3;
  EXPECT_NE(bad_stop.check().message().find("stop bits"), std::string::npos);
  SerialSettings bad_baud;
  bad_baud.baud = 0;
  EXPECT_FALSE(bad_baud.check());

  auto not_a_tty = openTermiosPort("/dev/null", SerialSettings{});
  ASSERT_FALSE(not_a_tty);
  EXPECT_NE(not_a_tty.message().find("/dev/null: not a terminal"), std::string::npos) << not_a_tty.message();

  auto pair = PtyPair::create();
  ASSERT_TRUE(pair);
  SerialSettings odd_baud;
  odd_baud.baud = 12345;
  auto odd = openTermiosPort((*pair)->slavePath(), odd_baud);
  ASSERT_FALSE(odd);
  EXPECT_NE(odd.message().find("baud 12345"), std::string::npos) << odd.message();
  // libserialport itself does not know pseudo-terminals; openSerialPort falls back.
  EXPECT_FALSE(openLibSerialPort((*pair)->slavePath(), SerialSettings{}));
}

TEST(SerialPort, ParsesParityAndFlowControlNames) {
  EXPECT_EQ(*parseParity("even"), Parity::kEven);
  EXPECT_EQ(*parseFlowControl("rtscts"), FlowControl::kRtsCts);
  for (Parity parity : {Parity::kNone, Parity::kOdd, Parity::kEven, Parity::kMark, Parity::kSpace}) {
    EXPECT_EQ(*parseParity(toString(parity)), parity);
  }
  for (FlowControl flow : {FlowControl::kNone, FlowControl::kXonXoff, FlowControl::kRtsCts, FlowControl::kDtrDsr}) {
    EXPECT_EQ(*parseFlowControl(toString(flow)), flow);
  }
  auto bad = parseParity("sometimes");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("'sometimes'"), std::string::npos);
  EXPECT_FALSE(parseFlowControl("hardware"));
}

// libserialport lists ports from sysfs; where a machine has none (a bare chroot or
// container), listing is an error that says so, never a crash or an empty success.
TEST(SerialPort, ListingPortsSucceedsOrSaysWhy) {
  auto ports = listSerialPorts();
  if (!std::filesystem::exists("/sys/class/tty")) {
    ASSERT_FALSE(ports);
    EXPECT_NE(ports.message().find("listing serial ports failed"), std::string::npos) << ports.message();
    return;
  }
  ASSERT_TRUE(ports) << ports.message();
  for (const auto& port : *ports) EXPECT_FALSE(port.name.empty());
}

}  // namespace
}  // namespace seampilot::robot
