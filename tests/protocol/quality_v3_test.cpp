// render and get_uvs in version 3 (SPEC.md §5.6, §5.8): their fixed parts end with the request's
// quality, at the documented offsets; versions 1 and 2 keep the old layouts and refuse the new one
// (and the other way round) by length; every quality field refuses what the spec does not allow.
#include <cmath>
#include <cstring>
#include <limits>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::frame_of;

Render v3_render(RenderQuality q) {
  Render m{.mode = RenderMode::Raytrace};
  m.quality = q;
  return m;
}

std::optional<MessageError> decode_error(const std::vector<uint8_t>& bytes, uint32_t version) {
  DecodeResult<Message> d = decode_message(frame_of(bytes), Limits{}, version);
  if (d.ok()) return std::nullopt;
  return d.error();
}

uint32_t u32_at(const Frame& f, size_t offset) {
  uint32_t v = 0;
  std::memcpy(&v, f.body.data() + offset, 4);
  return v;
}

TEST(QualityVersion3, RenderCarriesItsQualityAfterDelivery) {
  const RenderQuality q{.flags = kQualityExactPose | kQualityDirectionErrorSet,
                        .max_direction_error = 0.25f,
                        .texture_filter = TextureFilter::Trilinear,
                        .reference_samples = 4};
  const std::vector<uint8_t> bytes = encode(v3_render(q), 7);
  const Frame f = frame_of(bytes);
  ASSERT_EQ(f.body.size(), 80u);
  EXPECT_EQ(u32_at(f, 64), 3u);
  EXPECT_EQ(u32_at(f, 68), 0x3E800000u);  // 0.25f
  EXPECT_EQ(u32_at(f, 72), 2u);
  EXPECT_EQ(u32_at(f, 76), 4u);
  DecodeResult<Message> d = decode_message(f, Limits{}, 3);
  ASSERT_TRUE(d.ok()) << d.error().detail;
  EXPECT_EQ(std::get<Render>(d.value()).quality, std::optional<RenderQuality>(q));
  EXPECT_EQ(encode(d.value(), 7), bytes);
}

TEST(QualityVersion3, OlderLayoutsAreUnchangedAndTheVersionsDoNotMix) {
  const std::vector<uint8_t> old_render = encode(Render{}, 2);
  EXPECT_EQ(frame_of(old_render).body.size(), 64u);
  EXPECT_FALSE(decode_error(old_render, 1).has_value());
  EXPECT_FALSE(decode_error(old_render, 2).has_value());
  const std::optional<MessageError> short_v3 = decode_error(old_render, 3);
  ASSERT_TRUE(short_v3.has_value());
  EXPECT_EQ(short_v3->code, ErrorCode::TruncatedBody);
  const std::optional<MessageError> long_v2 = decode_error(encode(v3_render({}), 2), 2);
  ASSERT_TRUE(long_v2.has_value());
  EXPECT_EQ(long_v2->code, ErrorCode::TrailingBytes);

  const std::vector<uint8_t> old_uvs = encode(GetUvs{}, 2);
  EXPECT_EQ(frame_of(old_uvs).body.size(), 96u);
  EXPECT_EQ(decode_error(old_uvs, 3)->code, ErrorCode::TruncatedBody);
  GetUvs uvs;
  uvs.quality = UvQuality{.flags = kQualityDirectionErrorSet, .max_direction_error = 0.5f};
  const std::vector<uint8_t> new_uvs = encode(uvs, 2);
  const Frame f = frame_of(new_uvs);
  ASSERT_EQ(f.body.size(), 104u);
  EXPECT_EQ(u32_at(f, 96), kQualityDirectionErrorSet);
  EXPECT_EQ(u32_at(f, 100), 0x3F000000u);  // 0.5f
  DecodeResult<Message> d = decode_message(f, Limits{}, 3);
  ASSERT_TRUE(d.ok()) << d.error().detail;
  EXPECT_EQ(std::get<GetUvs>(d.value()), uvs);
  EXPECT_EQ(decode_error(new_uvs, 2)->code, ErrorCode::TrailingBytes);
}

TEST(QualityVersion3, EveryFieldRefusesWhatTheSpecDoesNotAllow) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const struct Case {
    RenderQuality q;
    const char* says;
    ErrorCode code = ErrorCode::InvalidField;
  } refused[] = {
      {{.flags = 1u << 2}, "reserved bits"},
      {{.flags = kQualityDirectionErrorSet, .max_direction_error = -0.5f}, "max_direction_error must be in [0, 1000]"},
      {{.flags = kQualityDirectionErrorSet, .max_direction_error = -0.0f}, "max_direction_error must be in [0, 1000]"},
      {{.flags = kQualityDirectionErrorSet, .max_direction_error = 1000.5f},
       "max_direction_error must be in [0, 1000]"},
      {{.flags = kQualityDirectionErrorSet, .max_direction_error = nan},
       "max_direction_error",
       ErrorCode::NonFiniteFloat},
      {{.flags = kQualityDirectionErrorSet, .max_direction_error = inf},
       "max_direction_error",
       ErrorCode::NonFiniteFloat},
      {{.max_direction_error = 0.5f}, "must be 0 unless flags has direction_error_set"},
      {{.texture_filter = static_cast<TextureFilter>(3)}, "texture_filter is not a known value"},
      {{.reference_samples = 9}, "reference_samples"},
  };
  for (const Case& c : refused) {
    SCOPED_TRACE(c.says);
    const std::optional<MessageError> e = validate(Message(v3_render(c.q)));
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->code, c.code);
    EXPECT_NE(e->detail.find(c.says), std::string::npos) << e->detail;
  }
  for (const RenderQuality& ok : {RenderQuality{}, RenderQuality{.flags = kQualityDirectionErrorSet},
                                  RenderQuality{.flags = kQualityDirectionErrorSet, .max_direction_error = 1000.0f},
                                  RenderQuality{.texture_filter = TextureFilter::Bilinear, .reference_samples = 8}})
    EXPECT_FALSE(validate(Message(v3_render(ok))).has_value());

  GetUvs uvs;
  uvs.quality = UvQuality{.flags = kQualityExactPose};  // a render flag: not get_uvs's
  const std::optional<MessageError> e = validate(Message(uvs));
  ASSERT_TRUE(e.has_value());
  EXPECT_NE(e->detail.find("get_uvs flags: reserved bits set"), std::string::npos) << e->detail;
  uvs.quality = UvQuality{.max_direction_error = 2.0f};
  ASSERT_TRUE(validate(Message(uvs)).has_value());
}

TEST(QualityVersion3, TheDecoderAppliesTheSameRules) {
  std::vector<uint8_t> bytes = encode(v3_render({}), 4);
  bytes[kHeaderSize + 72] = 7;  // texture_filter 7
  const std::optional<MessageError> e = decode_error(bytes, 3);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->code, ErrorCode::InvalidField);
  EXPECT_EQ(e->detail, "render: texture_filter = 7 is not a known value");
}

}  // namespace
}  // namespace envmap::protocol
