// stats in version 3 (SPEC.md §5.10): a list of named counters, the thirteen of version 1 first,
// then any the daemon adds; names are checked both ways, and the versions do not mix.
#include <cstring>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::frame_of;

StatsReply sample() {
  StatsReply s{.uptime_ns = 1, .clients_connected = 2, .frames_rendered = 7, .bytes_sent = 13};
  s.counter_list = true;
  s.more = {{"environment_full_uploads", 3}, {"a9_", 0xFFFFFFFFFFFFFFFFull}};
  return s;
}

TEST(StatsVersion3, IsAListOfNamedCountersAtTheDocumentedOffsets) {
  const std::vector<uint8_t> bytes = encode(sample(), 4);
  const Frame f = frame_of(bytes);
  ASSERT_EQ(f.body.size(), 8u + 40u * 15u);
  uint32_t count = 0;
  std::memcpy(&count, f.body.data(), 4);
  EXPECT_EQ(count, 15u);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(f.body.data() + 8)), "uptime_ns");
  EXPECT_EQ(f.body[8 + 32], 1);  // its value
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(f.body.data() + 8 + 40 * 13)), "environment_full_uploads");
  DecodeResult<Message> d = decode_message(f, Limits{}, 3);
  ASSERT_TRUE(d.ok()) << d.error().detail;
  EXPECT_EQ(std::get<StatsReply>(d.value()), sample());
  EXPECT_EQ(encode(d.value(), 4), bytes);
  // The version 1 layout stays 104 bytes, and neither decodes as the other.
  const std::vector<uint8_t> old = encode(StatsReply{.uptime_ns = 1}, 4);
  EXPECT_EQ(frame_of(old).body.size(), 104u);
  EXPECT_FALSE(decode_message(frame_of(old), Limits{}, 3).ok());
  EXPECT_FALSE(decode_message(f, Limits{}, 2).ok());
}

// One encoding per reply: the thirteen named counters first, in their order (the libFuzzer decoder
// target found that a list without them decoded, and re-encoded with them: not the same bytes).
TEST(StatsVersion3, TheNamedCountersComeFirstInTheirOrderAndUnknownOnesAreKept) {
  std::vector<uint8_t> bytes = encode(StatsReply{.counter_list = true, .more = {{"zz_new", 5}}}, 4);
  DecodeResult<Message> d = decode_message(frame_of(bytes), Limits{}, 3);
  ASSERT_TRUE(d.ok()) << d.error().detail;
  EXPECT_EQ(std::get<StatsReply>(d.value()).more, (std::vector<StatsCounter>{{"zz_new", 5}}));
  // Entry 0 (uptime_ns) and entry 13 (zz_new) swapped: refused.
  std::vector<uint8_t> swapped = bytes;
  const size_t body = kHeaderSize;
  std::swap_ranges(swapped.begin() + body + 8, swapped.begin() + body + 8 + 40, swapped.begin() + body + 8 + 40 * 13);
  DecodeResult<Message> bad = decode_message(frame_of(swapped), Limits{}, 3);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().detail.find("counters[0] is 'zz_new', not uptime_ns"), std::string::npos) << bad.error().detail;
  // The fuzzer's case: an empty list (count 0) in an 8-byte body.
  std::vector<uint8_t> empty = encode(StatsReply{}, 4);
  empty.resize(kHeaderSize + 8);
  std::fill(empty.begin() + kHeaderSize, empty.end(), 0);
  empty[12] = 8;  // body_length 8 (little-endian at header offset 12)
  empty[13] = empty[14] = empty[15] = 0;
  DecodeResult<Message> none = decode_message(frame_of(empty), Limits{}, 3);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, ErrorCode::InvalidField);
}

TEST(StatsVersion3, BadNamesAndCountsAreRefused) {
  for (const char* bad :
       {"", "Upper", "9lead", "has space", "dash-ed", "uptime_ns", "thirty_two_characters_long_name_"}) {
    SCOPED_TRACE(bad);
    StatsReply s{.counter_list = true, .more = {{bad, 1}}};
    const std::optional<MessageError> e = validate(Message(s));
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->code, ErrorCode::InvalidField);
  }
  const StatsReply twice{.counter_list = true, .more = {{"x", 1}, {"x", 2}}};
  ASSERT_TRUE(validate(Message(twice)).has_value());
  const StatsReply old_with_more{.more = {{"x", 1}}};
  ASSERT_TRUE(validate(Message(old_with_more)).has_value()) << "version 1 and 2 stats have no list";
  // On the wire: a name not NUL-padded, and a count above 256.
  std::vector<uint8_t> bytes = encode(sample(), 4);
  std::vector<uint8_t> unpadded = bytes;
  unpadded[kHeaderSize + 8 + 30] = 'x';  // after uptime_ns's NUL
  const DecodeResult<Message> d = decode_message(frame_of(unpadded), Limits{}, 3);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().detail.find("not NUL-padded"), std::string::npos) << d.error().detail;
  std::vector<uint8_t> many = bytes;
  const uint32_t count = 257;
  std::memcpy(many.data() + kHeaderSize, &count, 4);
  EXPECT_FALSE(decode_message(frame_of(many), Limits{}, 3).ok());
}

}  // namespace
}  // namespace envmap::protocol
