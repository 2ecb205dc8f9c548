// decode_environment and decoded_environment_bytes (server/scene_state.h) for HDR uploads: the
// daemon's faces are io's tone-mapped decode with the daemon's exposure plus the request's, a file
// whose header disagrees with its descriptor or that is cut short is image_decode_failed naming the
// image, and the memory estimate counts the float pixels an HDR decode holds.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "io/cube_layout.h"
#include "io/hdr_image.h"
#include "io/image_file.h"
#include "server/scene_state.h"

namespace envmap::server {
namespace {

namespace p = envmap::protocol;

// A 3x2 grid of 8-texel faces in linear light: each face its own brightness, a gradient across.
std::vector<float> grid_pixels() {
  std::vector<float> rgb(24 * 16 * 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 24; ++x) {
      const int face = (y / 8) * 3 + x / 8;
      for (int c = 0; c < 3; ++c)
        rgb[static_cast<size_t>((y * 24 + x) * 3 + c)] =
            std::exp2(static_cast<float>(face - 3)) * (1.0f + 0.1f * static_cast<float>(x % 8 + c));
    }
  return rgb;
}

p::UploadEnvironment grid_upload(p::ImageFormat format, std::vector<uint8_t> file, float exposure) {
  p::UploadEnvironment m{.layout = p::EnvironmentLayout::Grid3x2, .images = {}, .exposure_stops = exposure};
  m.images.push_back({.format = format, .width = 24, .height = 16, .data = std::move(file)});
  return m;
}

TEST(EnvironmentDecode, HdrGridsAreIosToneMappedDecodeWithBothExposures) {
  const std::vector<float> rgb = grid_pixels();
  for (p::ImageFormat format : {p::ImageFormat::RadianceHdr, p::ImageFormat::OpenExr}) {
    const std::vector<uint8_t> file = format == p::ImageFormat::RadianceHdr
                                          ? io::encode_radiance(rgb.data(), 24, 16).value()
                                          : io::encode_openexr(rgb.data(), 24, 16).value();
    gl::CubeFaces faces;
    ASSERT_FALSE(decode_environment(grid_upload(format, file, 1.5f), faces, -0.5f).has_value());
    io::DecodeOptions options;
    options.tone.exposure_stops = 1.0f;  // -0.5 (the daemon's) + 1.5 (the request's)
    const Image whole = io::decode_image(file.data(), file.size(), "x", options).value();
    const Result<io::FaceImages> expected = io::faces_from_layout(whole, io::CubeLayout::Grid3x2);
    ASSERT_TRUE(expected.ok());
    for (size_t f = 0; f < 6; ++f) EXPECT_EQ(faces[f].rgba, expected.value()[f].rgba) << f;

    gl::CubeFaces other;
    ASSERT_FALSE(decode_environment(grid_upload(format, file, 0.0f), other, 0.0f).has_value());
    EXPECT_NE(other[0].rgba, faces[0].rgba) << "a stop of exposure changes the faces";
  }
}

TEST(EnvironmentDecode, BadHdrFilesAreDecodeFailuresNamingTheImage) {
  const std::vector<float> rgb = grid_pixels();
  const std::vector<uint8_t> file = io::encode_radiance(rgb.data(), 24, 16).value();
  gl::CubeFaces faces;
  p::UploadEnvironment wrong_size = grid_upload(p::ImageFormat::RadianceHdr, file, 0.0f);
  wrong_size.images[0].height = 8;
  wrong_size.images[0].width = 12;
  std::optional<p::MessageError> err = decode_environment(wrong_size, faces);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->code, p::ErrorCode::ImageDecodeFailed);
  EXPECT_EQ(err->detail, "upload_environment.images[0]: Radiance HDR: the file is 24x16, the request says 12x8");

  const std::vector<uint8_t> cut(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(file.size() - 10));
  err = decode_environment(grid_upload(p::ImageFormat::RadianceHdr, cut, 0.0f), faces);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->code, p::ErrorCode::ImageDecodeFailed);
  EXPECT_EQ(err->detail.rfind("upload_environment.images[0]: Radiance HDR: truncated", 0), 0u) << err->detail;

  // A Radiance file declared as OpenEXR.
  err = decode_environment(grid_upload(p::ImageFormat::OpenExr, file, 0.0f), faces);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->detail, "upload_environment.images[0]: declared OpenEXR, but its signature is Radiance HDR");
}

TEST(EnvironmentDecode, TheEstimateCountsAnHdrDecodesFloatPixels) {
  p::UploadEnvironment png{.layout = p::EnvironmentLayout::Grid3x2, .images = {}, .exposure_stops = 0.0f};
  png.images.push_back({.format = p::ImageFormat::Png, .width = 300, .height = 200, .data = {}});
  EXPECT_EQ(decoded_environment_bytes(png), 2u * 300 * 200 * 4);
  p::UploadEnvironment hdr = png;
  hdr.images[0].format = p::ImageFormat::OpenExr;
  EXPECT_EQ(decoded_environment_bytes(hdr), 2u * 300 * 200 * 4 + 300u * 200 * 16);
  // Six HDR faces decode one at a time: one float buffer at a time.
  p::UploadEnvironment six{.layout = p::EnvironmentLayout::SixFaces, .images = {}, .exposure_stops = 0.0f};
  for (int i = 0; i < 6; ++i)
    six.images.push_back({.format = p::ImageFormat::RadianceHdr, .width = 64, .height = 64, .data = {}});
  EXPECT_EQ(decoded_environment_bytes(six), 2u * 6 * 64 * 64 * 4 + 64u * 64 * 16);
}

}  // namespace
}  // namespace envmap::server
