#include "seampilot/robot/ddcmp_link.h"

#include <gtest/gtest.h>

#include "seampilot/robot/mock_serial.h"
#include "test_support.h"

namespace seampilot::robot::ddcmp {
namespace {

using namespace std::chrono_literals;

// Two links joined back to back, with optional byte surgery in between.
struct Wire {
  Link a;
  Link b;
  ManualClock clock;
  std::function<void(Bytes&)> a_to_b_filter;
  std::function<void(Bytes&)> b_to_a_filter;

  explicit Wire(const LinkOptions& options = {}) : a(options), b(options) {}

  void step(Duration dt = 1ms) {
    const TimePoint now = clock.now();
    a.tick(now);
    b.tick(now);
    Bytes from_a = a.takeOutput();
    if (a_to_b_filter) a_to_b_filter(from_a);
    b.receive(from_a, now);
    Bytes from_b = b.takeOutput();
    if (b_to_a_filter) b_to_a_filter(from_b);
    a.receive(from_b, now);
    clock.advance(dt);
  }
  void run(int steps, Duration dt = 1ms) {
    for (int i = 0; i < steps; ++i) step(dt);
  }
  void startBoth() {
    a.start(clock.now());
    b.start(clock.now());
    run(3);
  }
};

Bytes payloadOf(int i) {
  return {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i >> 8), 0x81, 0x05};
}

TEST(DdcmpLink, StartUpSendsTheStrtVectorAndBothEndsRun) {
  Link link;
  ManualClock clock;
  EXPECT_EQ(link.state(), LinkState::kHalted);
  link.start(clock.now());
  EXPECT_EQ(link.takeOutput(), (Bytes{0x05, 0x06, 0xC0, 0x00, 0x00, 0x01, 0x75, 0x95, 0xFF}));
  // Answer with the peer's STRT: we reply STACK and wait for its STACK / ACK.
  link.receive(encode(makeStrt()), clock.now());
  EXPECT_EQ(link.state(), LinkState::kAckStarting);
  EXPECT_EQ(link.takeOutput(), (Bytes{0x05, 0x07, 0xC0, 0x00, 0x00, 0x01, 0x48, 0x55, 0xFF}));
  link.receive(encode(makeStack()), clock.now());
  EXPECT_TRUE(link.isRunning());
  EXPECT_EQ(link.takeOutput(), encode(makeAck(0)));

  Wire wire;
  wire.startBoth();
  EXPECT_TRUE(wire.a.isRunning());
  EXPECT_TRUE(wire.b.isRunning());
}

TEST(DdcmpLink, RepeatsStrtUntilThePeerStarts) {
  Wire wire;
  wire.a.start(wire.clock.now());
  wire.run(1);
  wire.run(7000);  // 7 s: b is halted and ignores everything
  EXPECT_EQ(wire.a.state(), LinkState::kStarting);
  wire.b.start(wire.clock.now());
  wire.run(5);
  EXPECT_TRUE(wire.a.isRunning());
  EXPECT_TRUE(wire.b.isRunning());
}

TEST(DdcmpLink, StartsWhenOnlyOneSideRepeatsStrt) {
  Wire wire;
  wire.b.start(wire.clock.now());
  wire.b.takeOutput();  // b's first STRT is lost
  wire.a.start(wire.clock.now());
  wire.run(5);
  EXPECT_TRUE(wire.a.isRunning());
  EXPECT_TRUE(wire.b.isRunning());
}

TEST(DdcmpLink, DeliversInOrderPastTheSequenceWrap) {
  Wire wire;
  wire.startBoth();
  std::vector<Bytes> got_b, got_a;
  for (int i = 0; i < 600; ++i) {
    ASSERT_TRUE(wire.a.send(payloadOf(i), wire.clock.now()));
    if (i % 2 == 0) {
      ASSERT_TRUE(wire.b.send(payloadOf(i + 1000), wire.clock.now()));
    }
    wire.step();
    while (auto message = wire.b.takeMessage()) got_b.push_back(*message);
    while (auto message = wire.a.takeMessage()) got_a.push_back(*message);
  }
  wire.run(3);
  while (auto message = wire.b.takeMessage()) got_b.push_back(*message);
  ASSERT_EQ(got_b.size(), 600u);
  ASSERT_EQ(got_a.size(), 300u);
  for (int i = 0; i < 600; ++i) EXPECT_EQ(got_b[i], payloadOf(i));
  EXPECT_EQ(wire.a.unacknowledged(), 0u);
  EXPECT_EQ(wire.a.counters().retransmissions, 0u);
}

TEST(DdcmpLink, SendErrors) {
  Link halted;
  ManualClock clock;
  const Status not_running = halted.send({1}, clock.now());
  ASSERT_FALSE(not_running);
  EXPECT_NE(not_running.message().find("DDCMP link is halted"), std::string::npos) << not_running.message();

  Wire wire;
  wire.startBoth();
  EXPECT_TRUE(wire.a.send(Bytes(512, 1), wire.clock.now()));
  const Status too_long = wire.a.send(Bytes(513, 1), wire.clock.now());
  ASSERT_FALSE(too_long);
  EXPECT_NE(too_long.message().find("513 bytes"), std::string::npos);
  EXPECT_FALSE(wire.a.send({}, wire.clock.now()));
  for (int i = 1; i < 10; ++i) ASSERT_TRUE(wire.a.send({1}, wire.clock.now()));
  const Status full = wire.a.send({1}, wire.clock.now());
  ASSERT_FALSE(full);
  EXPECT_NE(full.message().find("no buffer: 10 messages"), std::string::npos) << full.message();

  LinkOptions bad;
  bad.max_strikes = 0;
  EXPECT_FALSE(bad.check());
  EXPECT_THROW(Link{bad}, ContractError);
}

TEST(DdcmpLink, DataCrcErrorIsNakedWithReason2AndRetransmitted) {
  Wire wire;
  wire.startBoth();
  int damaged = 0;
  wire.a_to_b_filter = [&](Bytes& bytes) {
    if (damaged == 0 && bytes.size() > kHeaderSize + 2 && bytes[0] == kSoh) {
      bytes[kHeaderSize + 1] ^= 0x04;
      ++damaged;
    }
  };
  Bytes seen_from_b;
  wire.b_to_a_filter = [&](Bytes& bytes) { seen_from_b.insert(seen_from_b.end(), bytes.begin(), bytes.end()); };
  ASSERT_TRUE(wire.a.send(payloadOf(1), wire.clock.now()));
  wire.run(3);
  // b's NAK: reason 2, RESP 0 (nothing received yet).
  const Bytes nak = encode(makeNak(NakReason::kDataCrc, 0));
  EXPECT_NE(std::search(seen_from_b.begin(), seen_from_b.end(), nak.begin(), nak.end()), seen_from_b.end());
  auto message = wire.b.takeMessage();
  ASSERT_TRUE(message);
  EXPECT_EQ(*message, payloadOf(1));
  EXPECT_EQ(wire.a.counters().naks_received, 1u);
  EXPECT_EQ(wire.a.counters().retransmissions, 1u);
  EXPECT_EQ(wire.b.counters().naks_sent, 1u);
}

TEST(DdcmpLink, LostMessageIsRecoveredByRepAndNak3) {
  LinkOptions options;
  options.retransmit_timeout = 50ms;
  Wire wire(options);
  wire.startBoth();
  bool dropped = false;
  wire.a_to_b_filter = [&](Bytes& bytes) {
    if (!dropped && !bytes.empty() && bytes[0] == kSoh) {
      bytes.clear();
      dropped = true;
    }
  };
  ASSERT_TRUE(wire.a.send(payloadOf(1), wire.clock.now()));
  wire.step();
  ASSERT_TRUE(wire.a.send(payloadOf(2), wire.clock.now()));  // arrives out of sequence, discarded
  wire.run(5);
  EXPECT_FALSE(wire.b.takeMessage());
  EXPECT_EQ(wire.b.counters().out_of_sequence, 1u);
  wire.run(60);  // past the retransmit timeout: REP 2, NAK reason 3 with RESP 0, go back
  EXPECT_EQ(wire.a.counters().reps_sent, 1u);
  EXPECT_EQ(wire.a.counters().naks_received, 1u);
  EXPECT_EQ(wire.b.takeMessage(), std::optional<Bytes>(payloadOf(1)));
  EXPECT_EQ(wire.b.takeMessage(), std::optional<Bytes>(payloadOf(2)));
  EXPECT_EQ(wire.a.unacknowledged(), 0u);
  EXPECT_EQ(wire.a.strikes(), 0);
}

TEST(DdcmpLink, RepForTheLastReceivedIsAcked) {
  Wire wire;
  wire.startBoth();
  ASSERT_TRUE(wire.a.send(payloadOf(1), wire.clock.now()));
  wire.run(2);
  wire.b.receive(encode(makeRep(1)), wire.clock.now());
  EXPECT_EQ(wire.b.takeOutput(), encode(makeAck(1)));
  wire.b.receive(encode(makeRep(3)), wire.clock.now());
  EXPECT_EQ(wire.b.takeOutput(), encode(makeNak(NakReason::kRepResponse, 1)));
}

TEST(DdcmpLink, HaltsAfterEightSuccessiveTimeouts) {
  LinkOptions options;
  options.retransmit_timeout = 100ms;
  Wire wire(options);
  wire.startBoth();
  wire.b.halt("test: peer gone");
  ASSERT_TRUE(wire.a.send(payloadOf(1), wire.clock.now()));
  wire.run(750);
  EXPECT_TRUE(wire.a.isRunning());
  EXPECT_EQ(wire.a.counters().timeouts, 7u);
  wire.run(60);
  EXPECT_EQ(wire.a.state(), LinkState::kHalted);
  EXPECT_NE(wire.a.haltReason().find("8 successive timeouts or NAKs"), std::string::npos) << wire.a.haltReason();
  EXPECT_FALSE(wire.a.send(payloadOf(2), wire.clock.now()));
}

TEST(DdcmpLink, HaltsAfterEightSuccessiveNaks) {
  LinkOptions options;
  options.retransmit_timeout = 50ms;
  Wire wire(options);
  wire.startBoth();
  wire.a_to_b_filter = [](Bytes& bytes) {
    if (!bytes.empty() && bytes[0] == kSoh) bytes[kHeaderSize] ^= 0xFF;  // every data message damaged
  };
  ASSERT_TRUE(wire.a.send(payloadOf(1), wire.clock.now()));
  // NAKs repeating a loss within the retransmit timeout rewind but count once: the link
  // halts after 8 counted NAKs, i.e. after 7 timeouts' worth of time.
  wire.run(340);
  EXPECT_TRUE(wire.a.isRunning());
  wire.run(60);
  EXPECT_EQ(wire.a.state(), LinkState::kHalted);
  EXPECT_NE(wire.a.haltReason().find("8 successive timeouts or NAKs (last: NAK, data CRC error)"), std::string::npos)
      << wire.a.haltReason();
  EXPECT_GT(wire.a.counters().repeated_naks, 100u);
  EXPECT_GT(wire.b.counters().naks_sent, 100u);
}

TEST(DdcmpLink, PeerRestartHaltsTheRunningLink) {
  Wire wire;
  wire.startBoth();
  wire.b.start(wire.clock.now());
  wire.run(2);
  EXPECT_EQ(wire.a.state(), LinkState::kHalted);
  EXPECT_TRUE(wire.a.peerRestarted());
  EXPECT_NE(wire.a.haltReason().find("restarted"), std::string::npos);
  wire.a.start(wire.clock.now());
  wire.run(5);
  EXPECT_TRUE(wire.a.isRunning());
  EXPECT_TRUE(wire.b.isRunning());
}

TEST(DdcmpLink, NoBufferNakWhenTheReceiverIsFull) {
  Wire wire;
  wire.startBoth();
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(wire.a.send(payloadOf(i), wire.clock.now()));
  wire.run(2);
  // b holds 10 undelivered messages; the 11th is refused with reason 8.
  ASSERT_TRUE(wire.a.send(payloadOf(10), wire.clock.now()));
  Bytes from_a = wire.a.takeOutput();
  wire.b.receive(from_a, wire.clock.now());
  const Bytes nak = wire.b.takeOutput();
  EXPECT_EQ(nak, encode(makeNak(NakReason::kNoBuffer, 10)));
  wire.a.receive(nak, wire.clock.now());  // acknowledges 1..10, sends 11 again at once
  for (int i = 0; i < 10; ++i) EXPECT_EQ(wire.b.takeMessage(), std::optional<Bytes>(payloadOf(i)));
  wire.run(2);
  EXPECT_EQ(wire.b.takeMessage(), std::optional<Bytes>(payloadOf(10)));
  EXPECT_EQ(wire.a.counters().retransmissions, 1u);
}

// The link over a line with bit errors at 1e-3 and dropped bytes: everything arrives, in
// order, exactly once.
TEST(DdcmpLink, ExactlyOnceInOrderOverANoisyLine) {
  ManualClock clock;
  FaultConfig noisy;
  noisy.bit_error_rate = 1e-3;
  noisy.drop_rate = 2e-4;
  noisy.delay = 500us;
  MockSerialPair line(clock, 77, noisy, noisy);
  auto end_a = line.takeA();
  auto end_b = line.takeB();
  LinkOptions options;
  options.retransmit_timeout = 30ms;
  // default max_strikes (8)
  Link a(options), b(options);
  a.start(clock.now());
  b.start(clock.now());
  std::uint8_t buffer[512];
  auto pump = [&](Link& link, Transport& end) {
    const TimePoint now = clock.now();
    link.tick(now);
    auto n = end.read(buffer, 0ns);
    ASSERT_TRUE(n);
    link.receive(std::span(buffer, *n), now);
    ASSERT_TRUE(end.write(link.takeOutput(), 0ns));
  };
  std::vector<Bytes> got;
  int sent = 0;
  for (int step = 0; step < 40000 && got.size() < 1000; ++step) {
    if (a.isRunning() && sent < 1000 && a.unacknowledged() < 4) {
      Bytes payload(30);
      for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(sent * 31 + i);
      ASSERT_TRUE(a.send(payload, clock.now()));
      ++sent;
    }
    pump(a, *end_a);
    pump(b, *end_b);
    while (auto message = b.takeMessage()) got.push_back(*message);
    clock.advance(1ms);
    ASSERT_NE(a.state(), LinkState::kHalted) << a.haltReason();
  }
  ASSERT_EQ(got.size(), 1000u);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(got[i].size(), 30u);
    for (std::size_t j = 0; j < 30; ++j) ASSERT_EQ(got[i][j], static_cast<std::uint8_t>(i * 31 + j)) << i;
  }
  EXPECT_GT(line.countersAToB().bits_flipped, 100u);
  EXPECT_GT(a.counters().retransmissions, 50u);
}

}  // namespace
}  // namespace seampilot::robot::ddcmp
