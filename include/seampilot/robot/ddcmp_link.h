// The DDCMP link state machine: start-up (STRT/STACK), numbered data messages with
// sequence numbers mod 256, ACK / NAK (with reason) / REP, retransmission, and the halt
// after a number of successive timeouts or NAKs. Pure: bytes in, bytes out, time passed
// in by the caller (an injectable clock), so every path is unit-testable.
//
// Defaults follow Adept's V+ implementation (../shared/notes/puma-link.md): messages up
// to 512 bytes, 10 buffers, retransmit timeout 3 s, 8 successive timeouts or NAKs halt.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "seampilot/robot/clock.h"
#include "seampilot/robot/ddcmp.h"

namespace seampilot::robot::ddcmp {

struct LinkOptions {
  Duration retransmit_timeout = std::chrono::seconds(3);  // also the STRT / STACK repeat interval
  int max_strikes = 8;                                    // successive timeouts or NAKs that halt
  std::size_t max_message = 512;
  std::size_t buffers = 10;  // messages in flight unacknowledged; received messages not yet taken
  std::uint8_t address = kDefaultAddress;

  [[nodiscard]] Status check() const;
};

enum class LinkState {
  kHalted,       // not started, or stopped (haltReason() says why)
  kStarting,     // ISTRT: sending STRT until STRT or STACK arrives
  kAckStarting,  // ASTRT: got STRT, sending STACK until STACK, ACK or data arrives
  kRunning,
};
std::string toString(LinkState state);

struct LinkCounters {
  std::uint64_t data_sent = 0;  // first transmissions
  std::uint64_t retransmissions = 0;
  std::uint64_t data_received = 0;  // accepted in sequence
  std::uint64_t duplicates = 0;     // already received, re-ACKed
  std::uint64_t out_of_sequence = 0;
  std::uint64_t naks_sent = 0;
  std::uint64_t naks_received = 0;
  std::uint64_t repeated_naks = 0;  // NAKs repeating a loss already counted
  std::uint64_t reps_sent = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t maintenance_ignored = 0;
};

class Link {
 public:
  explicit Link(const LinkOptions& options = {});

  // (Re)starts the protocol: sequence numbers to 0, queue STRT.
  void start(TimePoint now);
  void halt(const std::string& reason);

  // Queues `payload` as the next numbered message. Errors: link not running, payload
  // empty or above max_message, all buffers waiting for acknowledgement.
  Status send(Bytes payload, TimePoint now);
  void receive(std::span<const std::uint8_t> bytes, TimePoint now);
  // Fires the retransmit / start-up timers that are due.
  void tick(TimePoint now);

  // What to put on the line now (messages, then an ACK if one is owed and no data
  // message carried it).
  Bytes takeOutput();
  // The next data payload received in sequence, if any.
  std::optional<Bytes> takeMessage();

  [[nodiscard]] LinkState state() const { return state_; }
  [[nodiscard]] bool isRunning() const { return state_ == LinkState::kRunning; }
  [[nodiscard]] const std::string& haltReason() const { return halt_reason_; }
  // True once the peer sent STRT while the link was running (the peer restarted).
  [[nodiscard]] bool peerRestarted() const { return peer_restarted_; }
  [[nodiscard]] std::size_t unacknowledged() const { return outstanding_.size(); }
  [[nodiscard]] int strikes() const { return strikes_; }
  [[nodiscard]] std::optional<TimePoint> nextTimer() const { return timer_; }
  [[nodiscard]] const LinkCounters& counters() const { return counters_; }
  [[nodiscard]] const DecoderCounters& decoderCounters() const { return decoder_.counters(); }
  [[nodiscard]] const LinkOptions& options() const { return options_; }

 private:
  void onControl(const ControlMessage& message, TimePoint now);
  void onData(const DataMessage& message, TimePoint now);
  void onResp(std::uint8_t resp, TimePoint now);
  void nak(NakReason reason);
  void strike(const std::string& what);
  void enterRunning();
  void queueControl(const ControlMessage& message) { encode(message, control_out_); }

  LinkOptions options_;
  LinkState state_ = LinkState::kHalted;
  std::string halt_reason_ = "not started";
  bool peer_restarted_ = false;
  Decoder decoder_;

  // Sender: A = last acknowledged, N = last assigned; outstanding_ holds A+1..N.
  std::uint8_t acked_ = 0;
  std::uint8_t last_sent_num_ = 0;
  std::deque<Bytes> outstanding_;
  std::size_t next_to_transmit_ = 0;   // index into outstanding_
  std::size_t transmitted_count_ = 0;  // outstanding_[0..this) went out at least once
  // Receiver: R = last received in sequence.
  std::uint8_t received_ = 0;
  bool ack_owed_ = false;
  // The last NAK that counted as a strike (its RESP and time): NAKs repeating it within
  // the retransmit timeout (frames in flight behind a damaged one) rewind but do not count.
  std::optional<std::pair<std::uint8_t, TimePoint>> strike_nak_;
  bool rep_pending_ = false;  // a REP is out; the NAK (reason 3) answering it is no new strike
  std::deque<Bytes> delivered_;

  std::optional<TimePoint> timer_;
  int strikes_ = 0;
  Bytes control_out_;
  LinkCounters counters_;
};

}  // namespace seampilot::robot::ddcmp
