// Limits that configuration lowers, and version negotiation.
#include <set>
#include <string_view>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

TEST(Limits, DefaultsAreTheCeilingsAndPassTheirCheck) {
  EXPECT_EQ(Limits{}, Limits::protocol_maximum());
  EXPECT_FALSE(Limits{}.check().has_value());
}

TEST(Limits, LoweringTakesTheSmallerOfEachField) {
  Limits config;
  config.max_image_dimension = 1024;
  config.max_frame_bytes = 64u << 20;
  const Limits effective = Limits{}.lowered_to(config);
  EXPECT_EQ(effective.max_image_dimension, 1024u);
  EXPECT_EQ(effective.max_frame_bytes, 64u << 20);
  EXPECT_EQ(effective.max_mesh_vertices, Limits{}.max_mesh_vertices);
  Limits raised;
  raised.max_string_bytes = 1u << 30;
  EXPECT_EQ(Limits{}.lowered_to(raised).max_string_bytes, Limits{}.max_string_bytes);  // never raised
}

TEST(Limits, CheckNamesTheFieldOutsideItsRange) {
  Limits too_big;
  too_big.max_mesh_indices = Limits{}.max_mesh_indices + 1;
  ASSERT_TRUE(too_big.check().has_value());
  EXPECT_NE(too_big.check()->find("max_mesh_indices"), std::string::npos);
  Limits too_small;
  too_small.max_frame_bytes = 100;
  ASSERT_TRUE(too_small.check().has_value());
  EXPECT_NE(too_small.check()->find("max_frame_bytes"), std::string::npos);
}

TEST(Limits, LoweredLimitsAreEnforcedByTheDecoder) {
  Limits config;
  config.max_string_bytes = 64;
  const Hello hello{.client_name = std::string(65, 'n')};
  EXPECT_TRUE(testing::decode_encoded(hello).ok());
  DecodeResult<Message> lowered = testing::decode_encoded(hello, config);
  ASSERT_FALSE(lowered.ok());
  EXPECT_EQ(lowered.error().code, ErrorCode::LimitExceeded);
  EXPECT_NE(lowered.error().detail.find("max_string_bytes"), std::string::npos) << lowered.error().detail;
}

TEST(Version, NegotiationPicksTheHighestCommonVersion) {
  EXPECT_EQ(negotiate_version({1, 1}), 1u);
  EXPECT_EQ(negotiate_version({1, 5}, {1, 3}), 3u);
  EXPECT_EQ(negotiate_version({2, 4}, {3, 9}), 4u);
  EXPECT_EQ(negotiate_version({4, 5}, {1, 3}), std::nullopt);
  EXPECT_EQ(negotiate_version({3, 2}, {1, 9}), std::nullopt);  // an empty client range
}

TEST(Version, HelloFromANewerClientStillDecodes) {
  // A client that speaks 1..7 is valid; this library answers with its newest version, 4.
  DecodeResult<Message> hello = testing::decode_encoded(Hello{.min_version = 1, .max_version = 7});
  ASSERT_TRUE(hello.ok());
  const Hello& h = std::get<Hello>(hello.value());
  EXPECT_EQ(negotiate_version({h.min_version, h.max_version}), 4u);
}

TEST(Version, VersionFourIsServedBesideOneToThree) {
  EXPECT_EQ(kMinProtocolVersion, 1u);
  EXPECT_EQ(kMaxProtocolVersion, 4u);
  EXPECT_EQ(negotiate_version(VersionRange{}), 4u);  // a client of this library, a daemon of it
  EXPECT_EQ(negotiate_version({1, 1}), 1u);          // a version 1 client is still served
  EXPECT_EQ(negotiate_version({1, 2}), 2u);          // and a version 2 client
  EXPECT_EQ(negotiate_version({1, 3}), 3u);          // and a version 3 client
  EXPECT_EQ(negotiate_version({1, 4}, {1, 1}), 1u);  // a version 1 daemon is still usable
  EXPECT_EQ(negotiate_version({5, 5}), std::nullopt);
  EXPECT_EQ(Hello{}.max_version, 4u);
}

TEST(Version, NoVersionOneLayoutChanged) {
  // Version 2 only adds: the body sizes of every version 1 message are what SPEC.md §5 gave them.
  EXPECT_EQ(encode(Render{}, 1).size(), kHeaderSize + 64);
  EXPECT_EQ(encode(GetUvs{}, 1).size(), kHeaderSize + 96);
  EXPECT_EQ(encode(SelectScene{}, 1).size(), kHeaderSize + 96);
  EXPECT_EQ(encode(StatsReply{}, 1).size(), kHeaderSize + 104);
  EXPECT_EQ(encode(ReleaseMesh{.mesh = {1, 1}}, 1).size(), kHeaderSize + 8);
  EXPECT_EQ(encode(HelloReply{.version = 1}, 1).size(), kHeaderSize + 64);
  EXPECT_EQ(encode(ResourcesReply{}, 1).size(), kHeaderSize + kResourcesBodySize);
}

// The names themselves are checked against SPEC.md's tables (spec_tables_test.cpp); here, that they
// are distinct and that a value outside every table has none.
TEST(Names, EveryCodeAndTypeHasADistinctName) {
  std::set<std::string_view> names;
  size_t known = 0;
  for (uint32_t code = 0; code < 256; ++code) {
    if (!is_known_error_code(code)) continue;
    ++known;
    names.insert(error_code_name(static_cast<ErrorCode>(code)));
  }
  EXPECT_EQ(names.size(), known);  // no two codes share a name
  std::set<std::string_view> type_names;
  size_t known_types = 0;
  for (uint32_t type = 0; type <= 0xFFFF; ++type) {
    if (!is_known_message_type(static_cast<uint16_t>(type))) continue;
    ++known_types;
    type_names.insert(message_type_name(static_cast<MessageType>(type)));
  }
  EXPECT_EQ(type_names.size(), known_types);
  EXPECT_FALSE(is_known_message_type(0x0000));
  EXPECT_FALSE(is_known_error_code(0));
  EXPECT_EQ(error_code_name(static_cast<ErrorCode>(255)), "unknown");
}

}  // namespace
}  // namespace envmap::protocol
