// The framer: frames in any split, and each framing error at the first byte that proves it.
#include <algorithm>
#include <random>
#include <string>

#include "protocol/body_limits.h"
#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::put_u32;
using testing::sample_messages;

std::vector<uint8_t> sample_stream() {
  std::vector<uint8_t> stream;
  uint64_t id = 1;
  for (const Message& m : sample_messages()) encode_append(m, testing::request_id_for(m, id++), stream);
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

// ---- Body policy: refusing a frame from its header -----------------------------------------------

// One step as a comparable line: "frame ping 1", "refused ping 2 limit_exceeded", "need", "broken".
std::string describe(const ReadStep& step) {
  if (const Frame* f = std::get_if<Frame>(&step))
    return "frame " + std::string(message_type_name(f->header.message_type())) + " " +
           std::to_string(f->header.request_id) + " " + std::to_string(f->body.size());
  if (const RefusedFrame* r = std::get_if<RefusedFrame>(&step))
    return "refused " + std::string(message_type_name(r->header.message_type())) + " " +
           std::to_string(r->header.request_id) + " " + std::string(error_code_name(r->error.code));
  if (std::holds_alternative<FramingError>(step)) return "broken";
  return "need";
}

std::vector<std::string> drain_steps(FrameReader& reader) {
  std::vector<std::string> steps;
  for (;;) {
    ReadStep step = reader.next();
    if (std::holds_alternative<NeedMoreBytes>(step) || std::holds_alternative<FramingError>(step)) return steps;
    steps.push_back(describe(step));
  }
}

// The daemon's policy (body_limits.h), which refuses oversized request bodies from the header.
void use_request_policy(FrameReader& reader) {
  const Limits limits = reader.limits();
  reader.set_body_policy([limits](const FrameHeader& h) { return check_request_body(h, limits); });
}

// A ping header announcing `body_length` bytes of body, and that many zero bytes.
std::vector<uint8_t> oversized_ping(uint64_t request_id, uint32_t body_length) {
  std::vector<uint8_t> bytes = encode(Ping{}, request_id);
  put_u32(bytes, 12, body_length);
  bytes.resize(kHeaderSize + body_length, 0);
  return bytes;
}

TEST(FrameReaderBodyPolicy, A512MiBPingIsSkippedInBoundedMemoryAndTheStreamGoesOn) {
  const uint32_t huge = Limits{}.max_frame_bytes - kHeaderSize;  // the largest frame the framing allows
  std::vector<uint8_t> before = encode(Ping{.payload = 1}, 1);
  std::vector<uint8_t> header = encode(Ping{}, 2);
  put_u32(header, 12, huge);
  std::vector<uint8_t> after = encode(Ping{.payload = 3}, 3);
  encode_append(GetStats{}, 4, after);

  FrameReader reader;
  use_request_policy(reader);
  reader.feed(before);
  reader.feed(std::span(header).first(kHeaderSize));
  EXPECT_TRUE(reader.mid_frame());
  const std::vector<uint8_t> chunk(1u << 20, 0xAB);  // 1 MiB of body at a time, as a socket would give
  size_t most_buffered = 0;
  uint64_t fed = 0;
  while (fed < huge) {
    const size_t n = static_cast<size_t>(std::min<uint64_t>(chunk.size(), huge - fed));
    reader.feed(std::span(chunk).first(n));
    fed += n;
    most_buffered = std::max(most_buffered, reader.buffered_bytes());
  }
  reader.feed(after);
  // The ping before it, the header of the refused one: never a byte of its body.
  EXPECT_LE(most_buffered, before.size() + kHeaderSize);
  EXPECT_FALSE(reader.mid_frame());

  ReadStep first = reader.next();
  ASSERT_TRUE(std::holds_alternative<Frame>(first));
  EXPECT_EQ(std::get<Ping>(decode_message(std::get<Frame>(first)).value()).payload, 1u);
  ReadStep refused = reader.next();
  ASSERT_TRUE(std::holds_alternative<RefusedFrame>(refused)) << describe(refused);
  const RefusedFrame& r = std::get<RefusedFrame>(refused);
  EXPECT_EQ(r.header.request_id, 2u);
  EXPECT_EQ(r.header.body_length, huge);
  EXPECT_EQ(r.error.code, ErrorCode::LimitExceeded);
  EXPECT_NE(r.error.detail.find("ping"), std::string::npos) << r.error.detail;
  ReadStep third = reader.next();
  ASSERT_TRUE(std::holds_alternative<Frame>(third));
  DecodeResult<Message> ping = decode_message(std::get<Frame>(third));
  ASSERT_TRUE(ping.ok()) << ping.error().detail;
  EXPECT_EQ(std::get<Ping>(ping.value()).payload, 3u);
  EXPECT_EQ(describe(reader.next()), "frame get_stats 4 0");
  EXPECT_TRUE(std::holds_alternative<NeedMoreBytes>(reader.next()));
  EXPECT_EQ(reader.buffered_bytes(), 0u);
  EXPECT_FALSE(reader.broken());
}

// A stream mixing accepted frames, refusals of each kind, and an empty refused body.
std::vector<uint8_t> mixed_stream() {
  std::vector<uint8_t> stream = encode(Ping{.payload = 1}, 1);
  const std::vector<uint8_t> big = oversized_ping(2, 64);
  stream.insert(stream.end(), big.begin(), big.end());
  encode_append(UploadMesh{.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
                           .normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}},
                           .indices = {0, 1, 2}},
                3, stream);
  std::vector<uint8_t> unknown = encode(GetStats{}, 4);  // an unknown type with an empty body
  unknown[6] = 0x42;
  stream.insert(stream.end(), unknown.begin(), unknown.end());
  encode_append(Pong{.payload = 5}, 5, stream);  // a reply sent to the daemon
  encode_append(GetResources{}, 6, stream);
  std::vector<uint8_t> fat_stats = encode(GetStats{}, 7);  // get_stats has an empty body: 8 is too long
  put_u32(fat_stats, 12, 8);
  fat_stats.resize(kHeaderSize + 8, 0);
  stream.insert(stream.end(), fat_stats.begin(), fat_stats.end());
  encode_append(Ping{.payload = 8}, 8, stream);
  return stream;
}

const std::vector<std::string> kMixedSteps = {
    "frame ping 1 8",
    "refused ping 2 limit_exceeded",
    "frame upload_mesh 3 " + std::to_string(8 + 40 + 40 + 16),
    "refused unknown 4 unknown_message_type",
    "refused pong 5 wrong_direction",
    "frame get_resources 6 0",
    "refused get_stats 7 limit_exceeded",
    "frame ping 8 8",
};

TEST(FrameReaderBodyPolicy, RefusalsComeInStreamOrderAtEverySplit) {
  const std::vector<uint8_t> stream = mixed_stream();
  {
    FrameReader whole;
    use_request_policy(whole);
    whole.feed(stream);
    EXPECT_EQ(drain_steps(whole), kMixedSteps);
  }
  // Two feeds split at every byte boundary, draining after each.
  for (size_t cut = 0; cut <= stream.size(); ++cut) {
    FrameReader reader;
    use_request_policy(reader);
    reader.feed(std::span(stream).first(cut));
    std::vector<std::string> steps = drain_steps(reader);
    reader.feed(std::span(stream).subspan(cut));
    for (std::string& s : drain_steps(reader)) steps.push_back(std::move(s));
    ASSERT_EQ(steps, kMixedSteps) << "split at " << cut;
    EXPECT_FALSE(reader.mid_frame());
    EXPECT_EQ(reader.buffered_bytes(), 0u);
  }
  // One byte at a time.
  FrameReader reader;
  use_request_policy(reader);
  std::vector<std::string> steps;
  for (uint8_t b : stream) {
    reader.feed(std::span(&b, 1));
    for (std::string& s : drain_steps(reader)) steps.push_back(std::move(s));
  }
  EXPECT_EQ(steps, kMixedSteps);
}

TEST(FrameReaderBodyPolicy, ThePolicySeesEachCompleteHeaderOnce) {
  const std::vector<uint8_t> stream = mixed_stream();
  std::vector<uint64_t> seen;
  FrameReader reader;
  reader.set_body_policy([&seen](const FrameHeader& h) -> std::optional<MessageError> {
    seen.push_back(h.request_id);
    return std::nullopt;
  });
  for (uint8_t b : stream) reader.feed(std::span(&b, 1));
  EXPECT_EQ(seen, (std::vector<uint64_t>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(reader.frames_ready(), 8u);
  while (std::holds_alternative<Frame>(reader.next())) {}
  EXPECT_EQ(reader.frames_ready(), 0u);
}

TEST(FrameReaderBodyPolicy, WithoutAPolicyOrWithOneThatAcceptsNothingChanges) {
  const std::vector<uint8_t> stream = mixed_stream();
  FrameReader plain;
  plain.feed(stream);
  FrameReader accepting;
  accepting.set_body_policy([](const FrameHeader&) { return std::optional<MessageError>{}; });
  accepting.feed(stream);
  const std::vector<std::string> steps = drain_steps(plain);
  EXPECT_EQ(steps.size(), kMixedSteps.size());
  for (const std::string& s : steps) EXPECT_EQ(s.rfind("frame ", 0), 0u) << s;
  EXPECT_EQ(drain_steps(accepting), steps);
}

TEST(FrameReaderBodyPolicy, FramingErrorsStillBreakTheStreamFirst) {
  // The policy sees only headers that passed the framing checks.
  bool called = false;
  FrameReader reader;
  reader.set_body_policy([&called](const FrameHeader&) {
    called = true;
    return std::optional<MessageError>{MessageError{ErrorCode::LimitExceeded, "no"}};
  });
  std::vector<uint8_t> bytes = encode(Ping{}, 1);
  put_u32(bytes, 12, 13);  // misaligned
  reader.feed(bytes);
  EXPECT_TRUE(reader.broken());
  EXPECT_FALSE(called);
  EXPECT_TRUE(std::holds_alternative<FramingError>(reader.next()));
}

TEST(FrameReaderBodyPolicy, RefusedFramesBeforeABreakAreYieldedFirst) {
  FrameReader reader;
  use_request_policy(reader);
  std::vector<uint8_t> stream = oversized_ping(1, 16);
  stream.insert(stream.end(), {'j', 'u', 'n', 'k'});
  reader.feed(stream);
  EXPECT_EQ(describe(reader.next()), "refused ping 1 limit_exceeded");
  EXPECT_TRUE(std::holds_alternative<FramingError>(reader.next()));
}

}  // namespace
}  // namespace envmap::protocol
