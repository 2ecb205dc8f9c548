// upload_environment in its two layouts (SPEC.md §5.5): version 1 is unchanged and refuses the HDR
// formats exactly as it refuses any unknown format; version 2 carries exposure_stops and a reserved
// word after image_count, and the Radiance HDR and OpenEXR formats.
#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::frame_of;

UploadEnvironment strip(ImageFormat format, std::optional<float> exposure) {
  UploadEnvironment m{.layout = EnvironmentLayout::Strip6x1, .images = {}, .exposure_stops = exposure};
  m.images.push_back(EnvironmentImage{.format = format, .width = 6, .height = 1, .data = std::vector<uint8_t>(24, 7)});
  return m;
}

std::optional<MessageError> decode_error(const std::vector<uint8_t>& bytes, uint32_t version) {
  DecodeResult<Message> d = decode_message(frame_of(bytes), Limits{}, version);
  if (d.ok()) return std::nullopt;
  return d.error();
}

TEST(UploadEnvironmentVersions, VersionOneLayoutIsByteForByteTheOldOne) {
  const std::vector<uint8_t> bytes = encode(strip(ImageFormat::RawRgba8, std::nullopt), 5);
  const Frame f = frame_of(bytes);
  // layout, image_count, one 16-byte descriptor, 24 bytes of pixels: 8 + 16 + 24.
  ASSERT_EQ(f.body.size(), 48u);
  const std::vector<uint8_t> fixed(f.body.begin(), f.body.begin() + 24);
  EXPECT_EQ(fixed, (std::vector<uint8_t>{2, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 6, 0, 0, 0, 1, 0, 0, 0, 24, 0, 0, 0}));
  EXPECT_FALSE(decode_error(bytes, 1).has_value());
  EXPECT_TRUE(decode_error(bytes, 2).has_value()) << "version 2 reads an exposure where version 1 has a descriptor";
}

TEST(UploadEnvironmentVersions, VersionTwoCarriesTheExposureAfterImageCount) {
  const std::vector<uint8_t> bytes = encode(strip(ImageFormat::RawRgba8, 1.0f), 5);
  const Frame f = frame_of(bytes);
  ASSERT_EQ(f.body.size(), 56u);
  EXPECT_EQ(f.body[8], 0x00);  // 1.0f = 0x3F800000, little-endian
  EXPECT_EQ(f.body[11], 0x3F);
  EXPECT_EQ(f.body[12], 0);  // reserved
  EXPECT_EQ(f.body[16], 0);  // images[0].format
  DecodeResult<Message> d = decode_message(f, Limits{}, 2);
  ASSERT_TRUE(d.ok()) << d.error().detail;
  EXPECT_EQ(std::get<UploadEnvironment>(d.value()).exposure_stops, std::optional<float>(1.0f));
}

TEST(UploadEnvironmentVersions, VersionOneRefusesHdrFormatsAsUnknownFormats) {
  // A sender that writes format 2 in the version 1 layout (validate() would stop our encoder: the
  // bytes are patched after encoding).
  std::vector<uint8_t> bytes = encode(strip(ImageFormat::RawRgba8, std::nullopt), 5);
  std::vector<uint8_t> unknown = bytes;
  bytes[kHeaderSize + 8] = 2;    // radiance-hdr
  unknown[kHeaderSize + 8] = 9;  // no format in any version
  const std::optional<MessageError> hdr = decode_error(bytes, 1), other = decode_error(unknown, 1);
  ASSERT_TRUE(hdr && other);
  EXPECT_EQ(hdr->code, ErrorCode::InvalidField);
  EXPECT_EQ(hdr->code, other->code);
  EXPECT_EQ(hdr->detail, "upload_environment: images[0].format = 2 is not a known value");
  EXPECT_EQ(other->detail, "upload_environment: images[0].format = 9 is not a known value");
  // Version 2 knows 2 and 3, not 4.
  std::vector<uint8_t> v2 = encode(strip(ImageFormat::RawRgba8, 0.0f), 5);
  v2[kHeaderSize + 16] = 4;
  const std::optional<MessageError> four = decode_error(v2, 2);
  ASSERT_TRUE(four);
  EXPECT_EQ(four->detail, "upload_environment: images[0].format = 4 is not a known value");
}

TEST(UploadEnvironmentVersions, FieldRulesOfTheVersionTwoLayout) {
  auto patched = [](size_t offset, std::vector<uint8_t> value) {
    std::vector<uint8_t> b = encode(strip(ImageFormat::RawRgba8, 0.0f), 5);
    std::copy(value.begin(), value.end(), b.begin() + static_cast<std::ptrdiff_t>(kHeaderSize + offset));
    return b;
  };
  std::optional<MessageError> e = decode_error(patched(8, {0, 0, 0xC0, 0x7F}), 2);  // NaN
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, ErrorCode::NonFiniteFloat);
  e = decode_error(patched(8, {0, 0, 0x90, 0x41}), 2);  // 18.0
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, ErrorCode::InvalidField);
  EXPECT_EQ(e->detail, "upload_environment: exposure_stops 18 is outside [-16, 16]");
  e = decode_error(patched(12, {1}), 2);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, ErrorCode::InvalidField);

  // HDR images: the version 2 layout, and the file's signature.
  UploadEnvironment hdr = strip(ImageFormat::RadianceHdr, std::nullopt);
  std::optional<MessageError> v = validate(hdr);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->detail,
            "upload_environment: images[0].format radiance-hdr needs the version 2 layout (with exposure_stops)");
  hdr.exposure_stops = 0.0f;
  v = validate(hdr);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->detail, "upload_environment: images[0] is not a Radiance HDR file (no #?RADIANCE or #?RGBE signature)");
  hdr.images[0].format = ImageFormat::OpenExr;
  v = validate(hdr);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->detail, "upload_environment: images[0] is not an OpenEXR file (no magic number 76 2f 31 01)");
  const std::string sig = "#?RGBE\n";
  hdr.images[0] =
      EnvironmentImage{.format = ImageFormat::RadianceHdr, .width = 6, .height = 1, .data = {sig.begin(), sig.end()}};
  EXPECT_FALSE(validate(hdr).has_value());
}

}  // namespace
}  // namespace envmap::protocol
