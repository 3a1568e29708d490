#include "seampilot/robot/ddcmp_link.h"

namespace seampilot::robot::ddcmp {

using detail::concat;

Status LinkOptions::check() const {
  if (retransmit_timeout <= Duration::zero()) return Status::error("DDCMP retransmit timeout must be positive");
  if (max_strikes < 1) return Status::error(concat("DDCMP max strikes must be >= 1, got ", max_strikes));
  if (max_message < 1 || max_message > kMaxCount) {
    return Status::error(concat("DDCMP max message must be 1..16383 bytes, got ", max_message));
  }
  if (buffers < 1 || buffers > 127) return Status::error(concat("DDCMP buffers must be 1..127, got ", buffers));
  return Status::ok();
}

std::string toString(LinkState state) {
  switch (state) {
    case LinkState::kHalted:
      return "halted";
    case LinkState::kStarting:
      return "starting (STRT sent)";
    case LinkState::kAckStarting:
      return "starting (STACK sent)";
    case LinkState::kRunning:
      return "running";
  }
  return "?";
}

Link::Link(const LinkOptions& options) : options_(options), decoder_(options.max_message) {
  SP_CHECK(options.check().isOk(), options.check().isOk() ? "" : options.check().message());
}

void Link::start(TimePoint now) {
  state_ = LinkState::kStarting;
  halt_reason_.clear();
  peer_restarted_ = false;
  decoder_.reset();
  acked_ = last_sent_num_ = received_ = 0;
  outstanding_.clear();
  next_to_transmit_ = 0;
  transmitted_count_ = 0;
  delivered_.clear();
  ack_owed_ = false;
  strike_nak_.reset();
  rep_pending_ = false;
  strikes_ = 0;
  control_out_.clear();
  queueControl(makeStrt(options_.address));
  timer_ = now + options_.retransmit_timeout;
}

void Link::halt(const std::string& reason) {
  state_ = LinkState::kHalted;
  halt_reason_ = reason;
  timer_.reset();
  outstanding_.clear();
  next_to_transmit_ = 0;
  transmitted_count_ = 0;
  control_out_.clear();
  ack_owed_ = false;
}

Status Link::send(Bytes payload, TimePoint now) {
  if (state_ != LinkState::kRunning) {
    return Status::error("DDCMP link is " + toString(state_) + (halt_reason_.empty() ? "" : ": " + halt_reason_));
  }
  if (payload.empty() || payload.size() > options_.max_message) {
    return Status::error(concat("DDCMP message of ", payload.size(), " bytes (allowed 1..", options_.max_message, ")"));
  }
  if (outstanding_.size() >= options_.buffers) {
    return Status::error(concat("DDCMP no buffer: ", outstanding_.size(), " messages wait for acknowledgement"));
  }
  ++last_sent_num_;
  outstanding_.push_back(std::move(payload));
  ++counters_.data_sent;
  if (!timer_) timer_ = now + options_.retransmit_timeout;
  return Status::ok();
}

void Link::receive(std::span<const std::uint8_t> bytes, TimePoint now) {
  if (state_ == LinkState::kHalted) return;
  decoder_.feed(bytes);
  while (state_ != LinkState::kHalted) {
    auto event = decoder_.next();
    if (!event) break;
    const bool running = state_ == LinkState::kRunning;
    switch (event->kind) {
      case DecodeEvent::Kind::kControl:
        onControl(event->control, now);
        break;
      case DecodeEvent::Kind::kData:
        if (event->data.maintenance) {
          ++counters_.maintenance_ignored;
        } else {
          onData(event->data, now);
        }
        break;
      case DecodeEvent::Kind::kHeaderCrcError:
        if (running) nak(NakReason::kHeaderCrc);
        break;
      case DecodeEvent::Kind::kDataCrcError:
        if (running && !event->data.maintenance) {
          onResp(event->data.resp, now);  // the header itself passed its CRC
          nak(NakReason::kDataCrc);
        }
        break;
      case DecodeEvent::Kind::kTooLong:
        if (running) nak(NakReason::kMessageTooLong);
        break;
      case DecodeEvent::Kind::kFormatError:
        if (running) nak(NakReason::kHeaderFormat);
        break;
    }
  }
}

void Link::tick(TimePoint now) {
  if (!timer_ || now < *timer_) return;
  switch (state_) {
    case LinkState::kHalted:
      timer_.reset();
      return;
    case LinkState::kStarting:
      queueControl(makeStrt(options_.address));
      break;
    case LinkState::kAckStarting:
      queueControl(makeStack(options_.address));
      break;
    case LinkState::kRunning:
      if (outstanding_.empty()) {
        timer_.reset();
        return;
      }
      ++counters_.timeouts;
      strike("reply timeout");
      if (state_ != LinkState::kRunning) return;
      queueControl(makeRep(last_sent_num_, options_.address));
      ++counters_.reps_sent;
      rep_pending_ = true;
      break;
  }
  timer_ = now + options_.retransmit_timeout;
}

Bytes Link::takeOutput() {
  Bytes out = std::move(control_out_);
  control_out_.clear();
  if (state_ != LinkState::kRunning) return out;
  for (std::size_t i = next_to_transmit_; i < outstanding_.size(); ++i) {
    DataMessage message;
    message.resp = received_;
    message.num = static_cast<std::uint8_t>(acked_ + 1 + i);
    message.address = options_.address;
    message.payload = outstanding_[i];
    encode(message, out);
    if (i < transmitted_count_) ++counters_.retransmissions;
    ack_owed_ = false;  // the data message carries RESP
  }
  next_to_transmit_ = outstanding_.size();
  transmitted_count_ = outstanding_.size();
  if (ack_owed_) {
    encode(makeAck(received_, options_.address), out);
    ack_owed_ = false;
  }
  return out;
}

std::optional<Bytes> Link::takeMessage() {
  if (delivered_.empty()) return std::nullopt;
  Bytes message = std::move(delivered_.front());
  delivered_.pop_front();
  return message;
}

void Link::onControl(const ControlMessage& message, TimePoint now) {
  switch (message.type) {
    case ControlType::kStrt:
      if (state_ == LinkState::kStarting || state_ == LinkState::kAckStarting) {
        queueControl(makeStack(options_.address));
        state_ = LinkState::kAckStarting;
        timer_ = now + options_.retransmit_timeout;
      } else if (state_ == LinkState::kRunning) {
        peer_restarted_ = true;
        halt("the peer restarted the link (STRT received while running)");
      }
      return;
    case ControlType::kStack:
      if (state_ == LinkState::kStarting || state_ == LinkState::kAckStarting) {
        enterRunning();
        encode(makeAck(0, options_.address), control_out_);
      } else if (state_ == LinkState::kRunning) {
        ack_owed_ = true;  // our ACK of its STACK got lost
      }
      return;
    case ControlType::kAck:
      if (state_ == LinkState::kAckStarting && message.rcvr == 0) enterRunning();
      if (state_ == LinkState::kRunning) onResp(message.rcvr, now);
      return;
    case ControlType::kNak:
      if (state_ != LinkState::kRunning) return;
      ++counters_.naks_received;
      onResp(message.rcvr, now);
      if (!outstanding_.empty()) {
        next_to_transmit_ = 0;  // go back to A+1
        const auto reason = static_cast<NakReason>(message.subtype);
        if (reason == NakReason::kRepResponse && rep_pending_) {
          rep_pending_ = false;  // the answer to our REP: the timeout already counted
        } else if (strike_nak_ && strike_nak_->first == acked_ &&
                   now - strike_nak_->second < options_.retransmit_timeout) {
          // The same loss reported again (frames in flight behind the damaged one): resend, no new strike.
          ++counters_.repeated_naks;
        } else {
          strike_nak_ = std::pair{acked_, now};
          strike("NAK, " + toString(reason));
        }
        if (state_ == LinkState::kRunning) timer_ = now + options_.retransmit_timeout;
      }
      return;
    case ControlType::kRep:
      if (state_ != LinkState::kRunning) return;
      if (message.sndr == received_) {
        ack_owed_ = true;
      } else {
        nak(NakReason::kRepResponse);
      }
      return;
  }
}

void Link::onData(const DataMessage& message, TimePoint now) {
  if (state_ == LinkState::kAckStarting && message.resp == 0) enterRunning();
  if (state_ != LinkState::kRunning) return;
  onResp(message.resp, now);
  const auto expected = static_cast<std::uint8_t>(received_ + 1);
  if (message.num == expected) {
    if (delivered_.size() >= options_.buffers) {
      nak(NakReason::kNoBuffer);
      return;
    }
    received_ = expected;
    delivered_.push_back(message.payload);
    ++counters_.data_received;
    ack_owed_ = true;
  } else if (static_cast<std::uint8_t>(received_ - message.num) < 128) {
    ++counters_.duplicates;  // a retransmission of one we have: tell the sender again
    ack_owed_ = true;
  } else {
    ++counters_.out_of_sequence;  // a gap: the sender's timer and REP recover it
  }
}

void Link::onResp(std::uint8_t resp, TimePoint now) {
  const auto advance = static_cast<std::uint8_t>(resp - acked_);
  const auto in_flight = static_cast<std::uint8_t>(last_sent_num_ - acked_);
  if (advance == 0 || advance > in_flight) return;
  for (int i = 0; i < advance; ++i) outstanding_.pop_front();
  next_to_transmit_ = next_to_transmit_ > advance ? next_to_transmit_ - advance : 0;
  transmitted_count_ = transmitted_count_ > advance ? transmitted_count_ - advance : 0;
  acked_ = resp;
  strikes_ = 0;
  strike_nak_.reset();
  rep_pending_ = false;
  if (outstanding_.empty()) {
    timer_.reset();
  } else {
    timer_ = now + options_.retransmit_timeout;
  }
}

void Link::nak(NakReason reason) {
  encode(makeNak(reason, received_, options_.address), control_out_);
  ++counters_.naks_sent;
  ack_owed_ = false;  // the NAK carries RESP
}

void Link::strike(const std::string& what) {
  ++strikes_;
  if (strikes_ >= options_.max_strikes) {
    halt(concat(strikes_, " successive timeouts or NAKs (last: ", what, ")"));
  }
}

void Link::enterRunning() {
  state_ = LinkState::kRunning;
  strikes_ = 0;
  timer_.reset();
}

}  // namespace seampilot::robot::ddcmp
