// The framer: frames in any split, and each framing error at the first byte that proves it.
#include <random>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::put_u32;
using testing::sample_messages;

std::vector<uint8_t> sample_stream() {
  std::vector<uint8_t> stream;
  uint64_t id = 1;
  for (const Message& m : sample_messages()) encode_append(m, id++, stream);
  return stream;
}

std::vector<Frame> drain(FrameReader& reader, std::optional<FramingError>* error = nullptr) {
  std::vector<Frame> frames;
  for (;;) {
    ReadStep step = reader.next();
    if (Frame* frame = std::get_if<Frame>(&step)) {
      frames.push_back(std::move(*frame));
      continue;
    }
    if (error)
      if (FramingError* e = std::get_if<FramingError>(&step)) *error = *e;
    return frames;
  }
}

FramingError expect_framing_error(std::span<const uint8_t> bytes, const Limits& limits = Limits{}) {
  FrameReader reader(limits);
  reader.feed(bytes);
  std::optional<FramingError> error;
  EXPECT_TRUE(drain(reader, &error).empty());
  EXPECT_TRUE(error.has_value());
  EXPECT_TRUE(reader.broken());
  return error.value_or(FramingError{});
}

TEST(FrameReader, ByteAtATimeYieldsTheSameFramesAsOneFeed) {
  const std::vector<uint8_t> stream = sample_stream();
  FrameReader whole;
  whole.feed(stream);
  const std::vector<Frame> expected = drain(whole);
  ASSERT_EQ(expected.size(), sample_messages().size());

  FrameReader byte_by_byte;
  std::vector<Frame> got;
  for (uint8_t b : stream) {
    byte_by_byte.feed(std::span(&b, 1));
    for (Frame& f : drain(byte_by_byte)) got.push_back(std::move(f));
  }
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].body, expected[i].body);
    EXPECT_EQ(got[i].header.request_id, expected[i].header.request_id);
    EXPECT_TRUE(decode_message(got[i]).ok());
  }
  EXPECT_FALSE(byte_by_byte.mid_frame());
  EXPECT_EQ(byte_by_byte.buffered_bytes(), 0u);
}

TEST(FrameReader, RandomSplitsYieldTheSameFrames) {
  const std::vector<uint8_t> stream = sample_stream();
  std::mt19937 rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    FrameReader reader;
    size_t pos = 0, frames = 0;
    while (pos < stream.size()) {
      const size_t n = std::min<size_t>(stream.size() - pos, std::uniform_int_distribution<size_t>(1, 200)(rng));
      reader.feed(std::span(stream).subspan(pos, n));
      pos += n;
      frames += drain(reader).size();
    }
    EXPECT_EQ(frames, sample_messages().size());
  }
}

TEST(FrameReader, NeedsMoreBytesUntilTheFrameIsWhole) {
  const std::vector<uint8_t> bytes = encode(Ping{.payload = 5}, 1);
  FrameReader reader;
  reader.feed(std::span(bytes).first(bytes.size() - 1));
  EXPECT_TRUE(std::holds_alternative<NeedMoreBytes>(reader.next()));
  EXPECT_TRUE(reader.mid_frame());  // a disconnect now would cut a message
  EXPECT_EQ(reader.buffered_bytes(), bytes.size() - 1);
  reader.feed(std::span(bytes).last(1));
  EXPECT_TRUE(std::holds_alternative<Frame>(reader.next()));
  EXPECT_FALSE(reader.mid_frame());
}

TEST(FrameReader, WrongMagicIsReportedAtItsFirstByte) {
  const uint8_t http[] = {'G'};
  EXPECT_EQ(expect_framing_error(http).code, ErrorCode::BadMagic);
  std::vector<uint8_t> bytes = encode(Ping{}, 1);
  bytes[3] = 'Q';
  const FramingError error = expect_framing_error(std::span(bytes).first(4));
  EXPECT_EQ(error.code, ErrorCode::BadMagic);
  EXPECT_NE(error.detail.find("45 4d 41 51"), std::string::npos) << error.detail;
}

TEST(FrameReader, WrongFramingVersionBreaksTheStream) {
  std::vector<uint8_t> bytes = encode(Ping{}, 1);
  bytes[4] = 2;
  EXPECT_EQ(expect_framing_error(std::span(bytes).first(6)).code, ErrorCode::UnsupportedFrameVersion);
  bytes[4] = 1;
  bytes[5] = 1;  // version 0x0101
  EXPECT_EQ(expect_framing_error(bytes).code, ErrorCode::UnsupportedFrameVersion);
}

TEST(FrameReader, BodyLengthPastTheLimitBreaksTheStreamBeforeTheBody) {
  std::vector<uint8_t> header = encode(GetStats{}, 1);
  put_u32(header, 12, 0xFFFFFFF8u);  // 4 GiB: the 32-bit field's largest aligned value
  EXPECT_EQ(expect_framing_error(std::span(header).first(16)).code, ErrorCode::FrameTooLarge);

  Limits small;
  small.max_frame_bytes = 4096;
  put_u32(header, 12, 4096 - kHeaderSize);  // exactly at the limit: accepted
  FrameReader at_limit(small);
  at_limit.feed(header);
  EXPECT_FALSE(at_limit.broken());
  put_u32(header, 12, 4096 - kHeaderSize + 8);
  EXPECT_EQ(expect_framing_error(header, small).code, ErrorCode::FrameTooLarge);
}

TEST(FrameReader, MisalignedBodyLengthBreaksTheStream) {
  std::vector<uint8_t> bytes = encode(GetStats{}, 1);
  put_u32(bytes, 12, 13);
  EXPECT_EQ(expect_framing_error(bytes).code, ErrorCode::MisalignedBodyLength);
}

TEST(FrameReader, FramesBeforeTheBreakAreStillYieldedAndLaterBytesIgnored) {
  std::vector<uint8_t> stream = encode(Ping{.payload = 1}, 1);
  encode_append(Ping{.payload = 2}, 2, stream);
  const size_t garbage_at = stream.size();
  stream.insert(stream.end(), {'j', 'u', 'n', 'k', 0, 0, 0, 0});
  encode_append(Ping{.payload = 3}, 3, stream);
  FrameReader reader;
  reader.feed(stream);
  std::optional<FramingError> error;
  const std::vector<Frame> frames = drain(reader, &error);
  ASSERT_EQ(frames.size(), 2u);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code, ErrorCode::BadMagic);
  EXPECT_NE(error->detail.find("offset " + std::to_string(garbage_at)), std::string::npos) << error->detail;
  reader.feed(encode(Ping{}, 4));  // the stream stays broken
  EXPECT_TRUE(std::holds_alternative<FramingError>(reader.next()));
}

TEST(FrameReader, AnnouncedBodyCostsMemoryOnlyAsItArrives) {
  std::vector<uint8_t> header = encode(GetStats{}, 1);
  put_u32(header, 12, (256u << 20));  // announces 256 MiB
  FrameReader reader;
  reader.feed(header);
  EXPECT_EQ(reader.buffered_bytes(), kHeaderSize);
  EXPECT_TRUE(std::holds_alternative<NeedMoreBytes>(reader.next()));
}

TEST(FrameReader, EmptyBodiesCompleteWithTheirHeader) {
  const std::vector<uint8_t> bytes = encode(Ack{}, 8);
  ASSERT_EQ(bytes.size(), kHeaderSize);
  FrameReader reader;
  reader.feed(bytes);
  EXPECT_EQ(reader.frames_ready(), 1u);
}

}  // namespace
}  // namespace envmap::protocol
