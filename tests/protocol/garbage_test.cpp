// Random bytes and randomly damaged frames never crash the framer or the decoder, and whatever the
// decoder accepts re-encodes to exactly the bytes it came from (the encoding is canonical). A small
// version of protocol/fuzz/decode_fuzzer.cpp that runs everywhere, with a fixed seed.
#include <random>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

struct Outcome {
  size_t frames = 0;
  size_t accepted = 0;
  bool broken = false;
};

// Feeds `bytes` in random pieces, decodes every frame, checks the re-encoding of accepted ones.
Outcome feed_and_decode(std::span<const uint8_t> bytes, std::mt19937& rng, const Limits& limits = Limits{}) {
  Outcome outcome;
  FrameReader reader(limits);
  size_t pos = 0;
  while (pos < bytes.size()) {
    const size_t n = std::min<size_t>(bytes.size() - pos, std::uniform_int_distribution<size_t>(1, 64)(rng));
    reader.feed(bytes.subspan(pos, n));
    pos += n;
    for (;;) {
      ReadStep step = reader.next();
      const Frame* frame = std::get_if<Frame>(&step);
      if (!frame) break;
      ++outcome.frames;
      DecodeResult<Message> decoded = decode_message(*frame, limits);
      if (!decoded) {
        EXPECT_FALSE(is_framing_error(decoded.error().code));
        continue;
      }
      ++outcome.accepted;
      std::vector<uint8_t> original;
      append_header(frame->header, original);
      original.insert(original.end(), frame->body.begin(), frame->body.end());
      EXPECT_EQ(encode(decoded.value(), frame->header.request_id), original) << testing::type_name_of(decoded.value());
    }
  }
  outcome.broken = reader.broken();
  return outcome;
}

TEST(Garbage, RandomBytesNeverCrash) {
  std::mt19937 rng(20240601);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> bytes(std::uniform_int_distribution<size_t>(0, 512)(rng));
    for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
    const Outcome outcome = feed_and_decode(bytes, rng);
    EXPECT_EQ(outcome.frames, 0u);  // random bytes essentially never spell "EMAP"
  }
}

TEST(Garbage, RandomBodiesBehindValidHeadersNeverCrash) {
  std::mt19937 rng(7);
  size_t accepted = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    FrameHeader header;
    const auto& samples = testing::sample_messages();
    header.type = testing::frame_of(encode(samples[rng() % samples.size()], 1)).header.type;
    header.request_id = rng() % 3;
    header.flags = (rng() % 8 == 0) ? kFlagFdAttached : 0;
    std::vector<uint8_t> body(8 * std::uniform_int_distribution<size_t>(0, 24)(rng));
    for (uint8_t& b : body) b = static_cast<uint8_t>(rng() % 4 == 0 ? rng() : rng() % 3);  // small values reach deeper
    header.body_length = static_cast<uint32_t>(body.size());
    std::vector<uint8_t> bytes;
    append_header(header, bytes);
    bytes.insert(bytes.end(), body.begin(), body.end());
    const Outcome outcome = feed_and_decode(bytes, rng);
    EXPECT_EQ(outcome.frames, 1u);
    accepted += outcome.accepted;
  }
  EXPECT_GT(accepted, 0u);  // the loop does reach the accepting paths, not only the early refusals
}

TEST(Garbage, MutatedValidStreamsNeverCrash) {
  std::vector<uint8_t> stream;
  uint64_t id = 1;
  for (const Message& m : testing::sample_messages()) encode_append(m, testing::request_id_for(m, id++), stream);
  std::mt19937 rng(99);
  Limits tight;
  tight.max_frame_bytes = 4096;
  tight.max_string_bytes = 64;
  tight.max_image_dimension = 4;
  size_t accepted = 0, refused = 0, broken = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<uint8_t> bytes = stream;
    const int flips = std::uniform_int_distribution<int>(1, 8)(rng);
    for (int i = 0; i < flips; ++i) {
      uint8_t& b = bytes[rng() % bytes.size()];
      b = (rng() % 2) ? static_cast<uint8_t>(rng()) : static_cast<uint8_t>(b ^ (1u << (rng() % 8)));
    }
    if (rng() % 4 == 0) bytes.resize(rng() % bytes.size());  // cut anywhere
    const Outcome outcome = feed_and_decode(bytes, rng, (trial % 2) ? tight : Limits{});
    EXPECT_LE(outcome.accepted, outcome.frames);
    accepted += outcome.accepted;
    refused += outcome.frames - outcome.accepted;
    broken += outcome.broken ? 1 : 0;
  }
  // The damage reaches every outcome: frames that still decode (and re-encode exactly, checked in
  // feed_and_decode), frames the decoder refuses, and streams whose framing breaks.
  EXPECT_GT(accepted, 0u);
  EXPECT_GT(refused, 0u);
  EXPECT_GT(broken, 0u);
}

TEST(Garbage, TheUndamagedStreamDecodesWhole) {
  std::vector<uint8_t> stream;
  uint64_t id = 1;
  for (const Message& m : testing::sample_messages()) encode_append(m, testing::request_id_for(m, id++), stream);
  std::mt19937 rng(99);
  const Outcome outcome = feed_and_decode(stream, rng);
  EXPECT_EQ(outcome.frames, testing::sample_messages().size());
  EXPECT_EQ(outcome.accepted, outcome.frames);
  EXPECT_FALSE(outcome.broken);
}

}  // namespace
}  // namespace envmap::protocol
