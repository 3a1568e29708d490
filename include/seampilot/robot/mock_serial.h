// An in-memory serial line for tests: two endpoints, each direction with its own seeded
// fault model (byte drops, bit errors at a rate, duplicated bytes, latency with jitter,
// disconnect after a byte count or on demand). Time comes from a Clock, so with a
// ManualClock delays are simulated and reads never block.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>

#include "seampilot/robot/clock.h"
#include "seampilot/robot/transport.h"

namespace seampilot::robot {

struct FaultConfig {
  double drop_rate = 0.0;                               // probability that a byte is lost
  double bit_error_rate = 0.0;                          // probability that each bit is flipped
  double duplicate_rate = 0.0;                          // probability that a byte arrives twice
  Duration delay{0};                                    // latency of every byte
  Duration jitter{0};                                   // extra latency, uniform in [0, jitter]; order is kept
  std::optional<std::uint64_t> disconnect_after_bytes;  // the line dies after this many bytes written

  [[nodiscard]] Status check() const;
};

struct FaultCounters {
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_dropped = 0;
  std::uint64_t bits_flipped = 0;
  std::uint64_t bytes_duplicated = 0;
};

// Applies drop / bit error / duplicate to bytes one at a time. Seeded: same seed, same faults.
class FaultModel {
 public:
  FaultModel(const FaultConfig& config, std::uint64_t seed);
  // Appends what the line delivers for `byte` (nothing, the byte, or it twice).
  void apply(std::uint8_t byte, Bytes& out);
  [[nodiscard]] const FaultCounters& counters() const { return counters_; }
  [[nodiscard]] const FaultConfig& config() const { return config_; }
  void setConfig(const FaultConfig& config);
  Duration sampleLatency();

 private:
  FaultConfig config_;
  std::mt19937_64 rng_;
  FaultCounters counters_;
};

class MockSerialPair {
 public:
  // Direction a->b uses `a_to_b`, b->a uses `b_to_a`; seeds derive from `seed`.
  MockSerialPair(const Clock& clock, std::uint64_t seed, const FaultConfig& a_to_b = {},
                 const FaultConfig& b_to_a = {});
  ~MockSerialPair();

  // The two ends. Each may be called once; the transports share this pair's state and
  // stay valid after the pair object is gone.
  std::unique_ptr<Transport> takeA();
  std::unique_ptr<Transport> takeB();

  // Faults may change while the line runs (e.g. a burst of errors in mid-stream).
  void setFaults(const FaultConfig& a_to_b, const FaultConfig& b_to_a);
  // Cuts the line: both ends' reads and writes fail from now on.
  void disconnect();
  [[nodiscard]] bool isDisconnected() const;
  [[nodiscard]] FaultCounters countersAToB() const;
  [[nodiscard]] FaultCounters countersBToA() const;

  struct State;

 private:
  std::shared_ptr<State> state_;
  bool a_taken_ = false;
  bool b_taken_ = false;
};

// Wraps a transport (e.g. the simulator's pty master) and applies a fault model to the
// bytes it reads and, separately, to the bytes it writes. Delay applies to reads only.
class FaultInjectingTransport final : public Transport {
 public:
  FaultInjectingTransport(Transport& inner, const Clock& clock, const FaultConfig& incoming,
                          const FaultConfig& outgoing, std::uint64_t seed);
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Duration timeout) override;
  Status write(std::span<const std::uint8_t> bytes, Duration timeout) override;
  [[nodiscard]] std::string name() const override;
  void setFaults(const FaultConfig& incoming, const FaultConfig& outgoing);

 private:
  struct Pending {
    TimePoint due;
    std::uint8_t byte;
  };
  Transport& inner_;
  const Clock& clock_;
  FaultModel incoming_;
  FaultModel outgoing_;
  std::vector<Pending> pending_;
  std::size_t pending_head_ = 0;
  TimePoint last_due_{};
  std::uint64_t written_ = 0;
  bool disconnected_ = false;
};

}  // namespace seampilot::robot
