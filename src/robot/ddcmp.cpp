#include "seampilot/robot/ddcmp.h"

#include "seampilot/robot/crc16.h"

namespace seampilot::robot::ddcmp {
namespace {

void appendCrc(Bytes& out, std::size_t from) {
  const std::uint16_t crc = crc16Arc(std::span<const std::uint8_t>(out.data() + from, out.size() - from));
  out.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  out.push_back(static_cast<std::uint8_t>(crc >> 8));
}

bool isStartByte(std::uint8_t byte) {
  return byte == kSoh || byte == kEnq || byte == kDle;
}

bool isKnownControl(std::uint8_t type) {
  return type == 1 || type == 2 || type == 3 || type == 6 || type == 7;
}

}  // namespace

std::string toString(ControlType type) {
  switch (type) {
    case ControlType::kAck:
      return "ACK";
    case ControlType::kNak:
      return "NAK";
    case ControlType::kRep:
      return "REP";
    case ControlType::kStrt:
      return "STRT";
    case ControlType::kStack:
      return "STACK";
  }
  return "control type " + std::to_string(static_cast<int>(type));
}

std::string toString(NakReason reason) {
  switch (reason) {
    case NakReason::kHeaderCrc:
      return "header CRC error";
    case NakReason::kDataCrc:
      return "data CRC error";
    case NakReason::kRepResponse:
      return "REP response";
    case NakReason::kNoBuffer:
      return "no buffer";
    case NakReason::kReceiverOverrun:
      return "receiver overrun";
    case NakReason::kMessageTooLong:
      return "message too long";
    case NakReason::kHeaderFormat:
      return "header format error";
  }
  return "NAK reason " + std::to_string(static_cast<int>(reason));
}

ControlMessage makeStrt(std::uint8_t address) {
  return {ControlType::kStrt, 0, static_cast<std::uint8_t>(kQsync | kSelect), 0, 0, address};
}
ControlMessage makeStack(std::uint8_t address) {
  return {ControlType::kStack, 0, static_cast<std::uint8_t>(kQsync | kSelect), 0, 0, address};
}
ControlMessage makeAck(std::uint8_t resp, std::uint8_t address) {
  return {ControlType::kAck, 0, 0, resp, 0, address};
}
ControlMessage makeNak(NakReason reason, std::uint8_t resp, std::uint8_t address) {
  return {ControlType::kNak, static_cast<std::uint8_t>(reason), 0, resp, 0, address};
}
ControlMessage makeRep(std::uint8_t num, std::uint8_t address) {
  return {ControlType::kRep, 0, 0, 0, num, address};
}

void encode(const ControlMessage& message, Bytes& out, bool fill) {
  const std::size_t start = out.size();
  out.push_back(kEnq);
  out.push_back(static_cast<std::uint8_t>(message.type));
  out.push_back(static_cast<std::uint8_t>((message.subtype & 0x3F) | (message.flags & 0xC0)));
  out.push_back(message.rcvr);
  out.push_back(message.sndr);
  out.push_back(message.address);
  appendCrc(out, start);
  if (fill) out.push_back(kDel);
}

void encode(const DataMessage& message, Bytes& out, bool fill) {
  const std::size_t count = message.payload.size();
  SP_CHECK(count > 0 && count <= kMaxCount, "DDCMP data payload must be 1..16383 bytes, got ", count);
  const std::size_t start = out.size();
  out.push_back(message.maintenance ? kDle : kSoh);
  out.push_back(static_cast<std::uint8_t>(count & 0xFF));
  out.push_back(static_cast<std::uint8_t>(((count >> 8) & 0x3F) | (message.flags & 0xC0)));
  out.push_back(message.resp);
  out.push_back(message.num);
  out.push_back(message.address);
  appendCrc(out, start);
  const std::size_t payload_start = out.size();
  out.insert(out.end(), message.payload.begin(), message.payload.end());
  appendCrc(out, payload_start);
  if (fill) out.push_back(kDel);
}

Bytes encode(const ControlMessage& message, bool fill) {
  Bytes out;
  encode(message, out, fill);
  return out;
}

Bytes encode(const DataMessage& message, bool fill) {
  Bytes out;
  encode(message, out, fill);
  return out;
}

Decoder::Decoder(std::size_t max_payload) : max_payload_(max_payload) {
  SP_CHECK(max_payload > 0 && max_payload <= kMaxCount, "max payload ", max_payload);
}

void Decoder::feed(std::span<const std::uint8_t> bytes) {
  if (head_ == buffer_.size()) {
    buffer_.clear();
    head_ = 0;
  } else if (head_ > 4096 && head_ * 2 > buffer_.size()) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

void Decoder::reset() {
  buffer_.clear();
  head_ = 0;
  at_boundary_ = true;
}

std::optional<DecodeEvent> Decoder::next() {
  while (head_ < buffer_.size()) {
    const std::uint8_t first = buffer_[head_];
    if (!isStartByte(first)) {
      if (first == kDel || first == kSyn) {
        ++counters_.fill_bytes;
      } else {
        ++counters_.garbage_bytes;
        // A damaged start byte where a message should begin: report it like a damaged
        // header, so the sender repeats at once instead of after its timeout.
        if (at_boundary_) {
          at_boundary_ = false;
          ++head_;
          return DecodeEvent{DecodeEvent::Kind::kHeaderCrcError, {}, {}};
        }
      }
      ++head_;
      continue;
    }
    if (buffer_.size() - head_ < kHeaderSize) return std::nullopt;
    const std::uint8_t* header = buffer_.data() + head_;
    if (crc16Arc(std::span<const std::uint8_t>(header, kHeaderSize)) != 0) {
      // Not a message start after all: move on by one byte and keep scanning.
      ++counters_.header_crc_errors;
      ++head_;
      const bool expected_here = at_boundary_;
      at_boundary_ = false;
      if (expected_here) return DecodeEvent{DecodeEvent::Kind::kHeaderCrcError, {}, {}};
      continue;
    }
    if (first == kEnq) {
      DecodeEvent event;
      head_ += kHeaderSize;
      at_boundary_ = true;
      if (!isKnownControl(header[1])) {
        event.kind = DecodeEvent::Kind::kFormatError;
        return event;
      }
      event.kind = DecodeEvent::Kind::kControl;
      event.control = {static_cast<ControlType>(header[1]),
                       static_cast<std::uint8_t>(header[2] & 0x3F),
                       static_cast<std::uint8_t>(header[2] & 0xC0),
                       header[3],
                       header[4],
                       header[5]};
      return event;
    }
    DecodeEvent event;
    event.data.maintenance = first == kDle;
    event.data.flags = static_cast<std::uint8_t>(header[2] & 0xC0);
    event.data.resp = header[3];
    event.data.num = header[4];
    event.data.address = header[5];
    const std::size_t count = header[1] | (static_cast<std::size_t>(header[2] & 0x3F) << 8);
    if (count == 0) {
      head_ += kHeaderSize;
      at_boundary_ = true;
      event.kind = DecodeEvent::Kind::kFormatError;
      return event;
    }
    if (count > max_payload_) {
      // The payload that follows is scanned as garbage (already NAKed: not at a boundary).
      head_ += kHeaderSize;
      at_boundary_ = false;
      event.kind = DecodeEvent::Kind::kTooLong;
      return event;
    }
    if (buffer_.size() - head_ < kHeaderSize + count + 2) return std::nullopt;
    const std::uint8_t* payload = header + kHeaderSize;
    const bool good = crc16Arc(std::span<const std::uint8_t>(payload, count + 2)) == 0;
    if (good) {
      event.kind = DecodeEvent::Kind::kData;
      event.data.payload.assign(payload, payload + count);
    } else {
      ++counters_.data_crc_errors;
      event.kind = DecodeEvent::Kind::kDataCrcError;
    }
    head_ += kHeaderSize + count + 2;
    at_boundary_ = true;
    return event;
  }
  return std::nullopt;
}

}  // namespace seampilot::robot::ddcmp
