#include "seampilot/robot/mock_serial.h"

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <mutex>

namespace seampilot::robot {

using detail::concat;

Status FaultConfig::check() const {
  for (const auto& [name, rate] : {std::pair{"drop rate", drop_rate}, std::pair{"bit error rate", bit_error_rate},
                                   std::pair{"duplicate rate", duplicate_rate}}) {
    if (!(rate >= 0.0 && rate <= 1.0)) return Status::error(concat(name, " must be in [0, 1], got ", rate));
  }
  if (delay < Duration::zero() || jitter < Duration::zero()) return Status::error("delay and jitter must be >= 0");
  return Status::ok();
}

FaultModel::FaultModel(const FaultConfig& config, std::uint64_t seed) : config_(config), rng_(seed) {
  SP_CHECK(config.check().isOk(), config.check().isOk() ? "" : config.check().message());
}

void FaultModel::setConfig(const FaultConfig& config) {
  SP_CHECK(config.check().isOk(), config.check().isOk() ? "" : config.check().message());
  config_ = config;
}

void FaultModel::apply(std::uint8_t byte, Bytes& out) {
  ++counters_.bytes_in;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (config_.drop_rate > 0.0 && unit(rng_) < config_.drop_rate) {
    ++counters_.bytes_dropped;
    return;
  }
  if (config_.bit_error_rate > 0.0) {
    for (int bit = 0; bit < 8; ++bit) {
      if (unit(rng_) < config_.bit_error_rate) {
        byte = static_cast<std::uint8_t>(byte ^ (1u << bit));
        ++counters_.bits_flipped;
      }
    }
  }
  out.push_back(byte);
  if (config_.duplicate_rate > 0.0 && unit(rng_) < config_.duplicate_rate) {
    out.push_back(byte);
    ++counters_.bytes_duplicated;
  }
}

Duration FaultModel::sampleLatency() {
  if (config_.jitter <= Duration::zero()) return config_.delay;
  std::uniform_int_distribution<Duration::rep> extra(0, config_.jitter.count());
  return config_.delay + Duration(extra(rng_));
}

// ---- MockSerialPair ----

struct MockSerialPair::State {
  struct Channel {
    Channel(const FaultConfig& config, std::uint64_t seed) : faults(config, seed) {}
    FaultModel faults;
    std::deque<std::pair<TimePoint, std::uint8_t>> bytes;  // due time, byte; due times never decrease
    std::uint64_t written = 0;
  };
  State(const Clock& c, std::uint64_t seed, const FaultConfig& a_to_b, const FaultConfig& b_to_a)
      : clock(c), channels{Channel(a_to_b, seed * 2 + 1), Channel(b_to_a, seed * 2 + 2)} {}

  const Clock& clock;
  std::mutex mutex;
  std::condition_variable changed;
  Channel channels[2];  // [0] a->b, [1] b->a
  bool disconnected = false;
};

namespace {

class MockEndpoint final : public Transport {
 public:
  MockEndpoint(std::shared_ptr<MockSerialPair::State> state, int outgoing, std::string name)
      : state_(std::move(state)), outgoing_(outgoing), name_(std::move(name)) {}

  Result<std::size_t> read(std::span<std::uint8_t> buffer, Duration timeout) override {
    auto& state = *state_;
    auto& channel = state.channels[1 - outgoing_];
    std::unique_lock lock(state.mutex);
    const TimePoint deadline = state.clock.now() + timeout;
    while (true) {
      if (state.disconnected) return Status::error(name_ + ": disconnected");
      const TimePoint now = state.clock.now();
      std::size_t n = 0;
      while (n < buffer.size() && !channel.bytes.empty() && channel.bytes.front().first <= now) {
        buffer[n++] = channel.bytes.front().second;
        channel.bytes.pop_front();
      }
      if (n > 0) return n;
      if (!state.clock.isRealTime() || now >= deadline) return std::size_t{0};
      TimePoint wake = deadline;
      if (!channel.bytes.empty()) wake = std::min(wake, channel.bytes.front().first);
      state.changed.wait_until(lock, wake);
    }
  }

  Status write(std::span<const std::uint8_t> bytes, Duration /*timeout*/) override {
    auto& state = *state_;
    auto& channel = state.channels[outgoing_];
    {
      std::lock_guard lock(state.mutex);
      if (state.disconnected) return Status::error(name_ + ": disconnected");
      const TimePoint now = state.clock.now();
      Bytes delivered;
      for (std::uint8_t byte : bytes) {
        const auto& limit = channel.faults.config().disconnect_after_bytes;
        if (limit && channel.written >= *limit) {
          state.disconnected = true;
          channel.bytes.clear();
          state.changed.notify_all();
          return Status::error(concat(name_, ": disconnected after ", channel.written, " bytes"));
        }
        ++channel.written;
        delivered.clear();
        channel.faults.apply(byte, delivered);
        for (std::uint8_t out : delivered) {
          TimePoint due = now + channel.faults.sampleLatency();
          if (!channel.bytes.empty()) due = std::max(due, channel.bytes.back().first);  // a line keeps order
          channel.bytes.emplace_back(due, out);
        }
      }
    }
    state.changed.notify_all();
    return Status::ok();
  }

  [[nodiscard]] std::string name() const override { return name_; }

 private:
  std::shared_ptr<MockSerialPair::State> state_;
  int outgoing_;
  std::string name_;
};

}  // namespace

MockSerialPair::MockSerialPair(const Clock& clock, std::uint64_t seed, const FaultConfig& a_to_b,
                               const FaultConfig& b_to_a)
    : state_(std::make_shared<State>(clock, seed, a_to_b, b_to_a)) {}

MockSerialPair::~MockSerialPair() = default;

std::unique_ptr<Transport> MockSerialPair::takeA() {
  SP_CHECK(!a_taken_, "end A of the mock pair was already taken");
  a_taken_ = true;
  return std::make_unique<MockEndpoint>(state_, 0, "mock A");
}

std::unique_ptr<Transport> MockSerialPair::takeB() {
  SP_CHECK(!b_taken_, "end B of the mock pair was already taken");
  b_taken_ = true;
  return std::make_unique<MockEndpoint>(state_, 1, "mock B");
}

void MockSerialPair::setFaults(const FaultConfig& a_to_b, const FaultConfig& b_to_a) {
  std::lock_guard lock(state_->mutex);
  state_->channels[0].faults.setConfig(a_to_b);
  state_->channels[1].faults.setConfig(b_to_a);
}

void MockSerialPair::disconnect() {
  {
    std::lock_guard lock(state_->mutex);
    state_->disconnected = true;
    state_->channels[0].bytes.clear();
    state_->channels[1].bytes.clear();
  }
  state_->changed.notify_all();
}

bool MockSerialPair::isDisconnected() const {
  std::lock_guard lock(state_->mutex);
  return state_->disconnected;
}

FaultCounters MockSerialPair::countersAToB() const {
  std::lock_guard lock(state_->mutex);
  return state_->channels[0].faults.counters();
}

FaultCounters MockSerialPair::countersBToA() const {
  std::lock_guard lock(state_->mutex);
  return state_->channels[1].faults.counters();
}

// ---- FaultInjectingTransport ----

FaultInjectingTransport::FaultInjectingTransport(Transport& inner, const Clock& clock, const FaultConfig& incoming,
                                                 const FaultConfig& outgoing, std::uint64_t seed)
    : inner_(inner), clock_(clock), incoming_(incoming, seed * 2 + 1), outgoing_(outgoing, seed * 2 + 2) {}

void FaultInjectingTransport::setFaults(const FaultConfig& incoming, const FaultConfig& outgoing) {
  incoming_.setConfig(incoming);
  outgoing_.setConfig(outgoing);
}

Result<std::size_t> FaultInjectingTransport::read(std::span<std::uint8_t> buffer, Duration timeout) {
  if (disconnected_) return Status::error(name() + ": disconnected (fault injection)");
  auto deliver = [&]() -> std::size_t {
    const TimePoint now = clock_.now();
    std::size_t n = 0;
    while (n < buffer.size() && pending_head_ < pending_.size() && pending_[pending_head_].due <= now) {
      buffer[n++] = pending_[pending_head_++].byte;
    }
    if (pending_head_ == pending_.size()) {
      pending_.clear();
      pending_head_ = 0;
    }
    return n;
  };
  if (const std::size_t n = deliver(); n > 0) return n;
  // Wait no longer than until the next delayed byte is due.
  Duration wait = timeout;
  if (pending_head_ < pending_.size())
    wait = std::min(wait, std::max(Duration::zero(), pending_[pending_head_].due - clock_.now()));
  std::uint8_t raw[512];
  auto got = inner_.read(raw, wait);
  if (!got) return got;
  Bytes delivered;
  const TimePoint now = clock_.now();
  for (std::size_t i = 0; i < *got; ++i) {
    delivered.clear();
    incoming_.apply(raw[i], delivered);
    for (std::uint8_t byte : delivered) {
      last_due_ = std::max(last_due_, now + incoming_.sampleLatency());
      pending_.push_back({last_due_, byte});
    }
  }
  return deliver();
}

Status FaultInjectingTransport::write(std::span<const std::uint8_t> bytes, Duration timeout) {
  if (disconnected_) return Status::error(name() + ": disconnected (fault injection)");
  Bytes out;
  out.reserve(bytes.size() + 8);
  for (std::uint8_t byte : bytes) {
    const auto& limit = outgoing_.config().disconnect_after_bytes;
    if (limit && written_ >= *limit) {
      disconnected_ = true;
      if (!out.empty()) (void)inner_.write(out, timeout);
      return Status::error(concat(name(), ": disconnected after ", written_, " bytes (fault injection)"));
    }
    ++written_;
    outgoing_.apply(byte, out);
  }
  return inner_.write(out, timeout);
}

std::string FaultInjectingTransport::name() const {
  return inner_.name() + " (with faults)";
}

}  // namespace seampilot::robot
