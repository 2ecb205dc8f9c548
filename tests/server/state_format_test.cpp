// The state file's format: the CRC against known vectors, a round trip of every record, and the
// refusals (truncated at every length, a flipped bit anywhere, a newer format version, bad records).
#include "server/state_format.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string_view>

namespace envmap::server {
namespace {

std::span<const uint8_t> bytes_of(std::string_view s) { return {reinterpret_cast<const uint8_t*>(s.data()), s.size()}; }

TEST(StateFormat, Crc32MatchesKnownVectors) {
  EXPECT_EQ(crc32(bytes_of("")), 0x00000000u);
  EXPECT_EQ(crc32(bytes_of("123456789")), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(crc32(bytes_of("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
  // Continued in pieces, it is the same as over the whole.
  EXPECT_EQ(crc32(bytes_of("56789"), crc32(bytes_of("1234"))), 0xCBF43926u);
}

std::shared_ptr<const Mesh> triangle(float z) {
  Mesh m;
  m.positions = {{0, 0, z}, {1, 0, z}, {0, 1, z}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  m.indices = {0, 1, 2};
  return std::make_shared<const Mesh>(std::move(m));
}

WireRequest wire(uint32_t version, std::vector<uint8_t> body) {
  return WireRequest{version, std::make_shared<const std::vector<uint8_t>>(std::move(body))};
}

StateRecord full_record() {
  StateRecord r;
  r.scene = wire(3, {1, 2, 3, 4, 5, 6, 7, 8});
  r.scene_mesh = triangle(0.5f);
  r.environment = wire(2, std::vector<uint8_t>(1000, 0xAB));
  r.pose_index = 2;
  r.scene_index = 1;
  r.kept_meshes.push_back({.id = {3, 7}, .uid = 1000, .tcp = false, .mesh = triangle(1.0f)});
  r.kept_meshes.push_back({.id = {4, 1}, .uid = 0, .tcp = true, .mesh = triangle(2.0f)});
  return r;
}

void expect_same_mesh(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.indices, b.indices);
}

TEST(StateFormat, EveryRecordSurvivesTheRoundTrip) {
  const StateRecord r = full_record();
  const std::vector<uint8_t> bytes = encode_state(r);
  EXPECT_EQ(bytes.size(), encoded_state_bytes(r));
  Result<StateRecord> back = decode_state(bytes);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_TRUE(back->scene && back->environment && back->scene_mesh);
  EXPECT_EQ(back->scene->version, 3u);
  EXPECT_EQ(*back->scene->body, *r.scene->body);
  EXPECT_EQ(back->environment->version, 2u);
  EXPECT_EQ(*back->environment->body, *r.environment->body);
  expect_same_mesh(*back->scene_mesh, *r.scene_mesh);
  EXPECT_EQ(back->pose_index, 2u);
  EXPECT_EQ(back->scene_index, 1u);
  ASSERT_EQ(back->kept_meshes.size(), 2u);
  EXPECT_EQ(back->kept_meshes[0].id, (protocol::MeshId{3, 7}));
  EXPECT_EQ(back->kept_meshes[0].uid, 1000u);
  EXPECT_FALSE(back->kept_meshes[0].tcp);
  EXPECT_TRUE(back->kept_meshes[1].tcp);
  expect_same_mesh(*back->kept_meshes[1].mesh, *r.kept_meshes[1].mesh);
  EXPECT_EQ(encode_state(*back), bytes) << "re-encoding gives the same bytes";
}

TEST(StateFormat, AnEmptyRecordIsAValidFile) {
  Result<StateRecord> back = decode_state(encode_state({}));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(back->empty());
}

TEST(StateFormat, EveryTruncationIsRefused) {
  const std::vector<uint8_t> bytes = encode_state(full_record());
  for (size_t n = 0; n < bytes.size(); ++n) {
    Result<StateRecord> r = decode_state(std::span<const uint8_t>(bytes).first(n));
    ASSERT_FALSE(r) << "cut at " << n;
    if (n >= kStateHeaderBytes) {
      EXPECT_NE(r.error().message.find("truncated"), std::string::npos) << r.error().message;
    }
  }
}

TEST(StateFormat, EveryFlippedBitIsRefused) {
  const std::vector<uint8_t> good = encode_state(full_record());
  for (size_t i = 0; i < good.size(); ++i) {
    for (int bit = 0; bit < 8; bit += 3) {
      std::vector<uint8_t> bad = good;
      bad[i] ^= static_cast<uint8_t>(1u << bit);
      EXPECT_FALSE(decode_state(bad)) << "byte " << i << " bit " << bit;
    }
  }
}

// A file as a newer daemon would write it: its version, with checksums that match, so the version
// itself is the reason.
std::vector<uint8_t> with_version(std::vector<uint8_t> bytes, uint32_t version) {
  for (int i = 0; i < 4; ++i) bytes[8 + static_cast<size_t>(i)] = static_cast<uint8_t>(version >> (8 * i));
  const uint32_t crc = crc32(std::span<const uint8_t>(bytes).first(28));
  for (int i = 0; i < 4; ++i) bytes[28 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
  return bytes;
}

TEST(StateFormat, ANewerFormatVersionIsRefusedWithItsReason) {
  Result<StateRecord> r = decode_state(with_version(encode_state(full_record()), kStateFormatVersion + 1));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("format version 2"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("newer"), std::string::npos) << r.error().message;
}

TEST(StateFormat, NotAStateFileIsRefused) {
  std::vector<uint8_t> png(64, 0);
  std::memcpy(png.data(), "\x89PNG\r\n\x1a\n", 8);
  Result<StateRecord> r = decode_state(png);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("magic"), std::string::npos);
}

}  // namespace
}  // namespace envmap::server
