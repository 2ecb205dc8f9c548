// Every message survives encode -> frame -> decode unchanged, and re-encodes to the same bytes.
#include <set>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::frame_of;
using testing::sample_messages;
using testing::type_name_of;

TEST(RoundTrip, EveryMessageDecodesToItself) {
  uint64_t request_id = 100;
  for (const Message& message : sample_messages()) {
    SCOPED_TRACE(type_name_of(message));
    const uint64_t id = testing::request_id_for(message, ++request_id);
    const std::vector<uint8_t> bytes = encode(message, id);
    EXPECT_EQ(bytes.size() % 8, 0u);
    const Frame frame = frame_of(bytes);
    EXPECT_EQ(frame.header.request_id, id);
    EXPECT_EQ(frame.header.version, kFrameVersion);
    DecodeResult<Message> decoded = decode_message(frame);
    ASSERT_TRUE(decoded.ok()) << decoded.error().detail;
    EXPECT_EQ(decoded.value(), message);
    EXPECT_EQ(encode(decoded.value(), id), bytes);
    EXPECT_FALSE(validate(message).has_value());
  }
}

TEST(RoundTrip, VersionTwoLayoutsDecodeOnlyAsVersionTwo) {
  for (const Message& message : testing::sample_messages_v2_layouts()) {
    SCOPED_TRACE(type_name_of(message));
    const std::vector<uint8_t> bytes = encode(message, 9);
    const Frame frame = frame_of(bytes);
    DecodeResult<Message> decoded = decode_message(frame, Limits{}, 2);
    ASSERT_TRUE(decoded.ok()) << decoded.error().detail;
    EXPECT_EQ(decoded.value(), message);
    EXPECT_EQ(encode(decoded.value(), 9), bytes);
    // Version 1 has 8 bytes fewer in the fixed part: the generation's bytes are not its.
    EXPECT_FALSE(decode_message(frame, Limits{}, 1).ok());
  }
}

TEST(RoundTrip, VersionOneLayoutsAreUnchangedAndRefusedAsVersionTwo) {
  const RenderedFrame v1{.width = 1, .height = 1, .inline_data = {1, 2, 3, 4}};
  const Frame framed = frame_of(encode(v1, 3));
  EXPECT_EQ(framed.body.size(), kFrameFixedBodySize + 8);
  EXPECT_FALSE(decode_message(framed, Limits{}, 2).ok());
  RenderedFrame v2 = v1;
  v2.environment_generation = 5;
  const Frame framed2 = frame_of(encode(v2, 3));
  EXPECT_EQ(framed2.body.size(), kFrameFixedBodySizeV2 + 8);
  // The generation sits right after the fixed fields of version 1, before the pixels.
  EXPECT_EQ(framed2.body[kFrameFixedBodySize], 5);
  EXPECT_EQ(framed2.body[kFrameFixedBodySizeV2], 1);
  const Frame uv1 = frame_of(encode(testing::first_sample<UvBufferReply>(), 3));
  UvBufferReply uv = testing::first_sample<UvBufferReply>();
  uv.environment_generation = 1;
  const Frame uv2 = frame_of(encode(uv, 3));
  EXPECT_EQ(uv2.body.size(), uv1.body.size() + 8);
}

TEST(RoundTrip, EventsTravelWithRequestIdZeroOnly) {
  const Event event{.kind = EventKind::SceneChanged, .generation = 4};
  EXPECT_TRUE(decode_message(frame_of(encode(event, 0))).ok());
  DecodeResult<Message> with_id = decode_message(frame_of(encode(event, 7)));
  ASSERT_FALSE(with_id.ok());
  EXPECT_EQ(with_id.error().code, ErrorCode::InvalidRequestId);
  EXPECT_TRUE(decode_reply(frame_of(encode(event, 0))).ok());
}

TEST(RoundTrip, SamplesCoverEveryMessageType) {
  std::set<uint16_t> seen;
  for (const Message& message : sample_messages()) seen.insert(frame_of(encode(message, 1)).header.type);
  for (uint32_t t = 0; t <= 0xFFFF; ++t)
    if (is_known_message_type(static_cast<uint16_t>(t))) {
      EXPECT_TRUE(seen.count(static_cast<uint16_t>(t))) << t;
    }
  EXPECT_EQ(seen.size(), std::variant_size_v<Message>);
}

TEST(RoundTrip, RequestsAndRepliesDecodeOnTheirOwnSide) {
  for (const Message& message : sample_messages()) {
    SCOPED_TRACE(type_name_of(message));
    const Frame frame = frame_of(encode(message, testing::request_id_for(message, 5)));
    const bool is_request = is_request_type(frame.header.type);
    DecodeResult<Request> as_request = decode_request(frame);
    DecodeResult<Reply> as_reply = decode_reply(frame);
    EXPECT_EQ(as_request.ok(), is_request);
    EXPECT_EQ(as_reply.ok(), !is_request);
    const ErrorCode refused = is_request ? as_reply.error().code : as_request.error().code;
    EXPECT_EQ(refused, ErrorCode::WrongDirection);
  }
}

TEST(RoundTrip, MemfdFrameSetsTheFdFlagAndCarriesNoBytes) {
  const RenderedFrame frame{.width = 4, .height = 4, .delivery = Delivery::Memfd, .memfd_size = 64};
  const Frame framed = frame_of(encode(frame, 3));
  EXPECT_TRUE(framed.header.fd_attached());
  EXPECT_EQ(framed.body.size(), kFrameFixedBodySize);
  const Frame inline_frame = frame_of(encode(RenderedFrame{.width = 1, .height = 1, .inline_data = {1, 2, 3, 4}}, 3));
  EXPECT_FALSE(inline_frame.header.fd_attached());
  EXPECT_EQ(inline_frame.body.size(), kFrameFixedBodySize + 8);  // 4 bytes padded to 8
}

TEST(RoundTrip, HeaderLayoutIsLittleEndianAtDocumentedOffsets) {
  const std::vector<uint8_t> bytes = encode(Ping{.payload = 0x1122334455667788ull}, 0x0102030405060708ull);
  const std::vector<uint8_t> expected = {'E', 'M', 'A',  'P',  1,    0,    8,    0,    0,    0,   0,
                                         0,   8,   0,    0,    0,    8,    7,    6,    5,    4,   3,
                                         2,   1,   0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11};
  EXPECT_EQ(bytes, expected);
}

TEST(RoundTrip, EncodeAppendsSeveralFramesToOneBuffer) {
  std::vector<uint8_t> stream;
  encode_append(Ping{.payload = 1}, 1, stream);
  encode_append(GetStats{}, 2, stream);
  encode_append(Message(Ping{.payload = 3}), 3, stream);
  const std::vector<Frame> frames = testing::frames_of(stream);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(std::get<Ping>(decode_message(frames[2]).value()).payload, 3u);
  EXPECT_EQ(frames[1].header.message_type(), MessageType::GetStats);
}

TEST(RoundTrip, ErrorReplyFromDecoderFailureIsSendable) {
  const MessageError error{ErrorCode::InvalidField, std::string(10000, 'x') + "\xC3\xA9"};
  const ErrorReply reply = make_error_reply(error, 0x0005);
  EXPECT_EQ(reply.message.size(), Limits{}.max_string_bytes);
  EXPECT_EQ(reply.failed_type, 0x0005);
  Limits tight;
  tight.max_string_bytes = 64;
  const std::string accented = std::string(63, 'a') + "\xC3\xA9";  // the é would straddle the cut
  EXPECT_EQ(make_error_reply(MessageError{ErrorCode::Busy, accented}, 1, tight).message, std::string(63, 'a'));
  EXPECT_TRUE(decode_message(frame_of(encode(reply, 9))).ok());
}

}  // namespace
}  // namespace envmap::protocol
