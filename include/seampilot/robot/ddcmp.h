// DDCMP framing on an asynchronous line (../shared/notes/puma-link.md, "Link layer").
// Pure functions and a streaming decoder; no I/O and no timers (ddcmp_link.h has those).
//
//   data:     SOH, count lo, (count hi 6 bits | QSYNC | SELECT), RESP, NUM, ADDR, CRC lo, CRC hi,
//             count payload bytes, data CRC lo, data CRC hi
//   control:  ENQ, TYPE, (SUBTYPE 6 bits | QSYNC | SELECT), RCVR, SNDR, ADDR, CRC lo, CRC hi
//
// CRC-16/ARC on the 6 header bytes and, separately, on the payload; one DEL fill byte
// follows each message.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "seampilot/robot/transport.h"

namespace seampilot::robot::ddcmp {

inline constexpr std::uint8_t kSoh = 0x81;  // numbered data message
inline constexpr std::uint8_t kEnq = 0x05;  // control message
inline constexpr std::uint8_t kDle = 0x90;  // maintenance message
inline constexpr std::uint8_t kDel = 0xFF;  // fill
inline constexpr std::uint8_t kSyn = 0x96;  // sync (synchronous lines; skipped like fill)
inline constexpr std::uint8_t kQsync = 0x40;
inline constexpr std::uint8_t kSelect = 0x80;
inline constexpr std::size_t kHeaderSize = 8;
inline constexpr std::size_t kMaxCount = 0x3FFF;  // 14-bit count field
inline constexpr std::uint8_t kDefaultAddress = 1;

enum class ControlType : std::uint8_t { kAck = 1, kNak = 2, kRep = 3, kStrt = 6, kStack = 7 };

enum class NakReason : std::uint8_t {
  kHeaderCrc = 1,
  kDataCrc = 2,
  kRepResponse = 3,
  kNoBuffer = 8,
  kReceiverOverrun = 9,
  kMessageTooLong = 16,
  kHeaderFormat = 17,
};

std::string toString(ControlType type);
std::string toString(NakReason reason);

struct ControlMessage {
  ControlType type = ControlType::kAck;
  std::uint8_t subtype = 0;  // 6 bits; the NAK reason for a NAK
  std::uint8_t flags = 0;    // QSYNC | SELECT
  std::uint8_t rcvr = 0;     // RESP: number of the last message received correctly
  std::uint8_t sndr = 0;     // NUM (REP: number of the last message sent)
  std::uint8_t address = kDefaultAddress;

  bool operator==(const ControlMessage&) const = default;
};

struct DataMessage {
  bool maintenance = false;  // DLE instead of SOH
  std::uint8_t flags = 0;    // QSYNC | SELECT
  std::uint8_t resp = 0;
  std::uint8_t num = 0;
  std::uint8_t address = kDefaultAddress;
  Bytes payload;

  bool operator==(const DataMessage&) const = default;
};

// STRT and STACK carry QSYNC | SELECT as in the note's vectors.
ControlMessage makeStrt(std::uint8_t address = kDefaultAddress);
ControlMessage makeStack(std::uint8_t address = kDefaultAddress);
ControlMessage makeAck(std::uint8_t resp, std::uint8_t address = kDefaultAddress);
ControlMessage makeNak(NakReason reason, std::uint8_t resp, std::uint8_t address = kDefaultAddress);
ControlMessage makeRep(std::uint8_t num, std::uint8_t address = kDefaultAddress);

// Appends the encoded message (and one DEL when `fill`) to `out`.
void encode(const ControlMessage& message, Bytes& out, bool fill = true);
// Throws ContractError for an empty payload or one longer than kMaxCount.
void encode(const DataMessage& message, Bytes& out, bool fill = true);
Bytes encode(const ControlMessage& message, bool fill = true);
Bytes encode(const DataMessage& message, bool fill = true);

struct DecodeEvent {
  enum class Kind {
    kControl,         // `control` holds the message
    kData,            // `data` holds the message (also maintenance)
    kHeaderCrcError,  // where a message was expected, a damaged header or start byte: NAK reason 1
    kDataCrcError,    // header fine (`data` has it, without payload), data CRC failed: NAK reason 2
    kTooLong,         // header fine, count above the receiver's limit: NAK reason 16
    kFormatError,     // header CRC fine but the header makes no sense: NAK reason 17
  };
  Kind kind = Kind::kControl;
  ControlMessage control;
  DataMessage data;
};

struct DecoderCounters {
  std::uint64_t garbage_bytes = 0;  // skipped while scanning for a start byte (fill not counted)
  std::uint64_t fill_bytes = 0;
  std::uint64_t header_crc_errors = 0;  // including those found while scanning garbage
  std::uint64_t data_crc_errors = 0;
};

// Streaming decoder: feed bytes as they arrive, take events. Framing is recovered by
// scanning for a start byte whose header CRC is valid. A header error (kHeaderCrcError)
// is reported only where a message was expected (at the start of the stream or right
// after the previous message and its fill): a start byte whose header CRC fails, or a
// byte there that is neither fill nor a start byte (the start byte itself damaged or
// lost). Stray start bytes inside garbage are skipped silently.
class Decoder {
 public:
  explicit Decoder(std::size_t max_payload = 512);
  void feed(std::span<const std::uint8_t> bytes);
  std::optional<DecodeEvent> next();
  void reset();
  [[nodiscard]] const DecoderCounters& counters() const { return counters_; }
  [[nodiscard]] std::size_t buffered() const { return buffer_.size() - head_; }

 private:
  std::size_t max_payload_;
  Bytes buffer_;
  std::size_t head_ = 0;
  bool at_boundary_ = true;
  DecoderCounters counters_;
};

}  // namespace seampilot::robot::ddcmp
