#include "seampilot/robot/ddcmp.h"

#include <gtest/gtest.h>

#include "seampilot/robot/crc16.h"
#include "test_support.h"

namespace seampilot::robot::ddcmp {
namespace {

Bytes randomPayload(std::size_t size) {
  Bytes bytes(size);
  for (auto& byte : bytes) byte = static_cast<std::uint8_t>(test::rng()() & 0xFF);
  return bytes;
}

std::vector<DecodeEvent> decodeAll(Decoder& decoder) {
  std::vector<DecodeEvent> events;
  while (auto event = decoder.next()) events.push_back(*event);
  return events;
}

TEST(DdcmpCodec, ControlVectorsFromTheNote) {
  EXPECT_EQ(encode(makeStrt(), false), (Bytes{0x05, 0x06, 0xC0, 0x00, 0x00, 0x01, 0x75, 0x95}));
  EXPECT_EQ(encode(makeStack(), false), (Bytes{0x05, 0x07, 0xC0, 0x00, 0x00, 0x01, 0x48, 0x55}));
  EXPECT_EQ(encode(makeAck(1), false), (Bytes{0x05, 0x01, 0x00, 0x01, 0x00, 0x01, 0xAD, 0x95}));
  // One DEL fill after each message.
  EXPECT_EQ(encode(makeStrt()), (Bytes{0x05, 0x06, 0xC0, 0x00, 0x00, 0x01, 0x75, 0x95, 0xFF}));
}

TEST(DdcmpCodec, NakAndRepLayout) {
  const Bytes nak = encode(makeNak(NakReason::kDataCrc, 7), false);
  ASSERT_EQ(nak.size(), kHeaderSize);
  EXPECT_EQ(Bytes(nak.begin(), nak.begin() + 6), (Bytes{0x05, 0x02, 0x02, 0x07, 0x00, 0x01}));
  EXPECT_EQ(crc16Arc(nak), 0);
  const Bytes rep = encode(makeRep(9), false);
  EXPECT_EQ(Bytes(rep.begin(), rep.begin() + 6), (Bytes{0x05, 0x03, 0x00, 0x00, 0x09, 0x01}));
  const Bytes too_long = encode(makeNak(NakReason::kMessageTooLong, 0), false);
  EXPECT_EQ(too_long[2], 16);
  const Bytes format = encode(makeNak(NakReason::kHeaderFormat, 0), false);
  EXPECT_EQ(format[2], 17);
}

TEST(DdcmpCodec, DataLayoutAndCrcs) {
  DataMessage message;
  message.resp = 3;
  message.num = 4;
  message.payload = randomPayload(300);  // count needs the high bits: 300 = 0x012C
  const Bytes bytes = encode(message);
  ASSERT_EQ(bytes.size(), kHeaderSize + 300 + 2 + 1);
  EXPECT_EQ(bytes[0], kSoh);
  EXPECT_EQ(bytes[1], 0x2C);
  EXPECT_EQ(bytes[2], 0x01);
  EXPECT_EQ(bytes[3], 3);
  EXPECT_EQ(bytes[4], 4);
  EXPECT_EQ(bytes[5], 1);
  EXPECT_EQ(crc16Arc(std::span(bytes.data(), kHeaderSize)), 0);
  EXPECT_EQ(crc16Arc(std::span(bytes.data() + kHeaderSize, 302)), 0);
  EXPECT_EQ(bytes.back(), kDel);
}

TEST(DdcmpCodec, EncodeRejectsEmptyOrOversizedPayload) {
  DataMessage empty;
  EXPECT_THROW(encode(empty), ContractError);
  DataMessage huge;
  huge.payload.resize(kMaxCount + 1);
  EXPECT_THROW(encode(huge), ContractError);
  EXPECT_THROW(Decoder(0), ContractError);
}

TEST(DdcmpCodec, RoundTripsRandomMessagesFedByteByByte) {
  Decoder decoder(512);
  std::vector<DataMessage> sent_data;
  std::vector<ControlMessage> sent_control;
  Bytes stream;
  for (int i = 0; i < 200; ++i) {
    if (test::rng()() % 3 == 0) {
      ControlMessage control = makeNak(NakReason::kNoBuffer, static_cast<std::uint8_t>(i));
      sent_control.push_back(control);
      encode(control, stream);
    } else {
      DataMessage data;
      data.resp = static_cast<std::uint8_t>(i * 7);
      data.num = static_cast<std::uint8_t>(i);
      data.payload = randomPayload(1 + test::rng()() % 512);
      sent_data.push_back(data);
      encode(data, stream);
    }
  }
  std::vector<DataMessage> got_data;
  std::vector<ControlMessage> got_control;
  for (std::uint8_t byte : stream) {
    decoder.feed(std::span(&byte, 1));
    while (auto event = decoder.next()) {
      ASSERT_TRUE(event->kind == DecodeEvent::Kind::kData || event->kind == DecodeEvent::Kind::kControl);
      if (event->kind == DecodeEvent::Kind::kData) got_data.push_back(event->data);
      if (event->kind == DecodeEvent::Kind::kControl) got_control.push_back(event->control);
    }
  }
  EXPECT_EQ(got_data, sent_data);
  EXPECT_EQ(got_control, sent_control);
  EXPECT_EQ(decoder.counters().garbage_bytes, 0u);
  EXPECT_EQ(decoder.counters().fill_bytes, 200u);
}

TEST(DdcmpCodec, ResynchronisesAfterGarbageWithStrayStartBytes) {
  Decoder decoder;
  Bytes stream = {0x00, 0x81, 0x12, 0x05, 0x05, 0x90, 0x33, 0x81, 0x81, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06};
  DataMessage data;
  data.num = 1;
  data.payload = {0xDE, 0xAD, 0x81, 0x05};
  encode(data, stream);
  stream.insert(stream.end(), {0x42, 0x05, 0x06});
  encode(makeAck(1), stream);
  decoder.feed(stream);
  const auto events = decodeAll(decoder);
  // Garbage where the first message was expected is reported once; inside the garbage,
  // stray start bytes with bad CRCs are not.
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].kind, DecodeEvent::Kind::kHeaderCrcError);
  EXPECT_EQ(events[1].kind, DecodeEvent::Kind::kData);
  EXPECT_EQ(events[1].data, data);
  EXPECT_EQ(events[2].kind, DecodeEvent::Kind::kHeaderCrcError);  // 0x42 after the data message
  EXPECT_EQ(events[3].kind, DecodeEvent::Kind::kControl);
  EXPECT_EQ(events[3].control, makeAck(1));
  EXPECT_GT(decoder.counters().garbage_bytes, 0u);
}

TEST(DdcmpCodec, HeaderCrcErrorWhereAMessageWasExpected) {
  Decoder decoder;
  Bytes stream = encode(makeAck(1));
  Bytes bad = encode(makeAck(2));
  bad[3] ^= 0x10;  // RESP damaged
  stream.insert(stream.end(), bad.begin(), bad.end());
  encode(makeAck(3), stream);
  decoder.feed(stream);
  const auto events = decodeAll(decoder);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].control, makeAck(1));
  EXPECT_EQ(events[1].kind, DecodeEvent::Kind::kHeaderCrcError);
  EXPECT_EQ(events[2].control, makeAck(3));
  EXPECT_EQ(decoder.counters().header_crc_errors, 1u);
}

TEST(DdcmpCodec, DataCrcErrorKeepsTheHeader) {
  Decoder decoder;
  DataMessage data;
  data.resp = 5;
  data.num = 6;
  data.payload = randomPayload(40);
  Bytes stream = encode(data);
  stream[kHeaderSize + 10] ^= 0x01;
  encode(makeAck(6), stream);
  decoder.feed(stream);
  const auto events = decodeAll(decoder);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, DecodeEvent::Kind::kDataCrcError);
  EXPECT_EQ(events[0].data.resp, 5);
  EXPECT_EQ(events[0].data.num, 6);
  EXPECT_EQ(events[1].control, makeAck(6));
}

TEST(DdcmpCodec, DamagedStartByteIsReportedWhereAMessageWasExpected) {
  Decoder decoder;
  Bytes stream = encode(makeAck(1));
  Bytes lost = encode(makeAck(2));
  lost[0] ^= 0x20;  // ENQ 0x05 -> 0x25
  stream.insert(stream.end(), lost.begin(), lost.end());
  encode(makeAck(3), stream);
  decoder.feed(stream);
  const auto events = decodeAll(decoder);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[1].kind, DecodeEvent::Kind::kHeaderCrcError);
  EXPECT_EQ(events[2].control, makeAck(3));
}

TEST(DdcmpCodec, DroppedPayloadByteCostsOnlyThatMessage) {
  Decoder decoder;
  DataMessage first;
  first.num = 1;
  first.payload = randomPayload(30);
  DataMessage second;
  second.num = 2;
  second.payload = randomPayload(30);
  Bytes stream = encode(first);
  stream.erase(stream.begin() + kHeaderSize + 3);  // the fill byte absorbs the slip
  encode(second, stream);
  decoder.feed(stream);
  const auto events = decodeAll(decoder);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, DecodeEvent::Kind::kDataCrcError);
  EXPECT_EQ(events[1].kind, DecodeEvent::Kind::kData);
  EXPECT_EQ(events[1].data, second);
}

TEST(DdcmpCodec, TooLongAndFormatErrors) {
  Decoder decoder(64);
  DataMessage big;
  big.num = 1;
  big.payload = Bytes(65, 0x00);
  Bytes stream = encode(big);
  // A control message with a valid CRC but an unknown type (4).
  Bytes unknown = {kEnq, 0x04, 0x00, 0x00, 0x00, 0x01};
  const std::uint16_t crc = crc16Arc(unknown);
  unknown.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  unknown.push_back(static_cast<std::uint8_t>(crc >> 8));
  stream.insert(stream.end(), unknown.begin(), unknown.end());
  encode(makeAck(1), stream);
  decoder.feed(stream);
  const auto events = decodeAll(decoder);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].kind, DecodeEvent::Kind::kTooLong);
  EXPECT_EQ(events[1].kind, DecodeEvent::Kind::kFormatError);
  EXPECT_EQ(events[2].control, makeAck(1));
}

TEST(DdcmpCodec, MaintenanceMessagesAreMarked) {
  Decoder decoder;
  DataMessage maintenance;
  maintenance.maintenance = true;
  maintenance.payload = {1, 2, 3};
  decoder.feed(encode(maintenance));
  auto event = decoder.next();
  ASSERT_TRUE(event);
  EXPECT_EQ(event->kind, DecodeEvent::Kind::kData);
  EXPECT_TRUE(event->data.maintenance);
  EXPECT_EQ(encode(maintenance)[0], kDle);
}

TEST(DdcmpCodec, WaitsForIncompleteMessages) {
  Decoder decoder;
  DataMessage data;
  data.payload = randomPayload(20);
  const Bytes bytes = encode(data);
  decoder.feed(std::span(bytes.data(), 5));
  EXPECT_FALSE(decoder.next());
  decoder.feed(std::span(bytes.data() + 5, 15));
  EXPECT_FALSE(decoder.next());
  decoder.feed(std::span(bytes.data() + 20, bytes.size() - 20));
  auto event = decoder.next();
  ASSERT_TRUE(event);
  EXPECT_EQ(event->data, data);
}

}  // namespace
}  // namespace seampilot::robot::ddcmp
