// Per-type body ceilings (body_limits.h): every valid request fits its type's ceiling, the fixed-size
// ones exactly, and only upload_mesh and upload_environment may be as large as a frame.
#include <set>

#include "protocol/body_limits.h"
#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::frame_of;
using testing::sample_messages;
using testing::type_name_of;

TEST(BodyLimits, EveryValidRequestFitsItsTypesCeiling) {
  for (const Message& message : sample_messages()) {
    SCOPED_TRACE(type_name_of(message));
    const Frame frame = frame_of(encode(message, 1));
    const std::optional<uint64_t> ceiling = max_request_body_bytes(frame.header.type, Limits{});
    EXPECT_EQ(ceiling.has_value(), is_request_type(frame.header.type));
    if (ceiling) {
      EXPECT_LE(frame.body.size(), *ceiling);
      EXPECT_FALSE(check_request_body(frame.header, Limits{}).has_value());
    }
  }
}

TEST(BodyLimits, FixedSizeRequestsHaveExactlyTheirSize) {
  const Limits limits;
  const std::pair<MessageType, uint64_t> fixed[] = {
      {MessageType::SelectScene, encode(SelectScene{}, 1).size() - kHeaderSize},
      {MessageType::Render,  // version 4: the longest
       encode(Render{.quality = RenderQuality{}, .preset_quality = RenderPresetQuality{}}, 1).size() - kHeaderSize},
      {MessageType::GetUvs,
       encode(GetUvs{.quality = UvQuality{}, .preset_quality = UvPresetQuality{}}, 1).size() - kHeaderSize},
      {MessageType::GetStats, 0},
      {MessageType::Ping, 8},
      {MessageType::ReleaseMesh, 8},
      {MessageType::ReleaseFrame, 8},
      {MessageType::GetResources, 0},
      {MessageType::KeepMesh, 8},
      {MessageType::GetAtlas, encode(GetAtlas{}, 1).size() - kHeaderSize},
      {MessageType::Subscribe, encode(Subscribe{}, 1).size() - kHeaderSize},
  };
  for (const auto& [type, size] : fixed) {
    SCOPED_TRACE(std::string(message_type_name(type)));
    EXPECT_EQ(max_request_body_bytes(static_cast<uint16_t>(type), limits), size);
  }
  EXPECT_EQ(max_request_body_bytes(static_cast<uint16_t>(MessageType::SelectScene), limits), 96u);
  EXPECT_EQ(max_request_body_bytes(static_cast<uint16_t>(MessageType::Render), limits), 96u);
  EXPECT_EQ(max_request_body_bytes(static_cast<uint16_t>(MessageType::GetUvs), limits), 112u);
}

TEST(BodyLimits, HelloIsBoundedByTheLongestName) {
  for (uint32_t max_string : {4096u, 100u, 64u}) {
    Limits limits;
    limits.max_string_bytes = max_string;
    const uint64_t ceiling = *max_request_body_bytes(static_cast<uint16_t>(MessageType::Hello), limits);
    EXPECT_EQ(ceiling, 16 + (max_string + 7) / 8 * 8);
    // The longest name the decoder accepts makes exactly the ceiling.
    const std::vector<uint8_t> longest = encode(Hello{.client_name = std::string(max_string, 'n')}, 1);
    EXPECT_EQ(longest.size() - kHeaderSize, ceiling);
    EXPECT_TRUE(decode_message(frame_of(longest), limits).ok());
  }
}

TEST(BodyLimits, OnlyUploadsMayBeAsLargeAsAFrame) {
  Limits limits;
  limits.max_frame_bytes = 1 << 20;
  std::set<uint16_t> large;
  for (uint32_t t = 0; t <= 0xFFFF; ++t) {
    const std::optional<uint64_t> ceiling = max_request_body_bytes(static_cast<uint16_t>(t), limits);
    EXPECT_EQ(ceiling.has_value(),
              is_known_message_type(static_cast<uint16_t>(t)) && is_request_type(static_cast<uint16_t>(t)))
        << t;
    // hello, with the longest name, is the largest of the others.
    if (ceiling && *ceiling > 16 + 4096) large.insert(static_cast<uint16_t>(t));
  }
  EXPECT_EQ(large, (std::set<uint16_t>{static_cast<uint16_t>(MessageType::UploadMesh),
                                       static_cast<uint16_t>(MessageType::UploadEnvironment)}));
  EXPECT_EQ(max_request_body_bytes(static_cast<uint16_t>(MessageType::UploadMesh), limits), (1u << 20) - kHeaderSize);
  EXPECT_EQ(max_request_body_bytes(static_cast<uint16_t>(MessageType::UploadEnvironment), Limits{}),
            Limits{}.max_frame_bytes - kHeaderSize);
}

TEST(BodyLimits, TheHeaderCheckGivesTheDecodersCodeSooner) {
  FrameHeader header;
  header.type = static_cast<uint16_t>(MessageType::Ping);
  header.request_id = 1;
  header.body_length = 8;
  EXPECT_FALSE(check_request_body(header, Limits{}).has_value());
  header.body_length = 16;  // the decoder would say trailing_bytes once it had them all
  ASSERT_TRUE(check_request_body(header, Limits{}).has_value());
  EXPECT_EQ(check_request_body(header, Limits{})->code, ErrorCode::LimitExceeded);
  header.type = 0x0042;
  EXPECT_EQ(check_request_body(header, Limits{})->code, ErrorCode::UnknownMessageType);
  EXPECT_NE(check_request_body(header, Limits{})->detail.find("0x0042"), std::string::npos);
  header.type = static_cast<uint16_t>(MessageType::Resources);
  EXPECT_EQ(check_request_body(header, Limits{})->code, ErrorCode::WrongDirection);
  header.type = static_cast<uint16_t>(MessageType::UploadEnvironment);
  header.body_length = Limits{}.max_frame_bytes - kHeaderSize;
  EXPECT_FALSE(check_request_body(header, Limits{}).has_value());
}

}  // namespace
}  // namespace envmap::protocol
