// Image sampling and PNG I/O.
#include "geometry/image.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "image_from_texels.h"

namespace envmap {
namespace {

Image make_test_pattern(int w, int h) {
  return test::image_from_texels(w, h, [](int x, int y) {
    return std::array<uint8_t, 4>{static_cast<uint8_t>(x * 7 + y * 3), static_cast<uint8_t>(x * x + y),
                                  static_cast<uint8_t>(255 - x * 5),
                                  static_cast<uint8_t>((x + y) % 2 == 0 ? 255 : 13 * y)};  // alpha must survive too
  });
}

std::string output_path(const std::string& name) {
  std::filesystem::create_directories(ENVMAP_TEST_OUTPUT_DIR);
  return std::string(ENVMAP_TEST_OUTPUT_DIR) + "/" + name;
}

// CRC-32 of PNG chunks (ISO 3309), so tests can build hostile headers that libpng accepts as well-formed.
uint32_t crc32(const std::vector<uint8_t>& bytes, size_t begin) {
  uint32_t c = 0xffffffffu;
  for (size_t i = begin; i < bytes.size(); ++i) {
    c ^= bytes[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

void append_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<uint8_t>(v >> shift));
}

void append_chunk(std::vector<uint8_t>& out, const char* type, const std::vector<uint8_t>& data) {
  append_u32(out, static_cast<uint32_t>(data.size()));
  const size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  append_u32(out, crc32(out, start));
}

// A PNG whose IHDR declares width x height of 8-bit RGBA, followed by a token IDAT: enough for libpng to
// read the header and hand it over.
std::vector<uint8_t> png_with_header(uint32_t width, uint32_t height) {
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
  std::vector<uint8_t> ihdr;
  append_u32(ihdr, width);
  append_u32(ihdr, height);
  ihdr.insert(ihdr.end(), {8, 6, 0, 0, 0});  // depth 8, RGBA, deflate, no filter, no interlace
  append_chunk(png, "IHDR", ihdr);
  append_chunk(png, "IDAT", {0x78, 0x9c, 0x63, 0x00, 0x00, 0x00, 0x01, 0x00, 0x01});
  append_chunk(png, "IEND", {});
  return png;
}

TEST(PngTest, FileRoundTripKeepsEveryByte) {
  const Image original = make_test_pattern(37, 23);
  const std::string path = output_path("image_test_round_trip.png");
  ASSERT_TRUE(write_png(path, original).ok());
  const Result<Image> back = read_png(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, 37);
  EXPECT_EQ(back->height, 23);
  EXPECT_EQ(back->rgba, original.rgba);
}

TEST(PngTest, MemoryRoundTripKeepsEveryByte) {
  const Image original = make_test_pattern(64, 1);
  const Result<std::vector<uint8_t>> bytes = encode_png(original);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message;
  ASSERT_GT(bytes->size(), 8u);
  EXPECT_EQ(bytes.value()[1], 'P');
  const Result<Image> back = decode_png(bytes->data(), bytes->size());
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, 64);
  EXPECT_EQ(back->height, 1);
  EXPECT_EQ(back->rgba, original.rgba);
}

TEST(PngTest, GarbageIsAnError) {
  const std::string garbage = "this is not a PNG file, not even close";
  const Result<Image> r = decode_png(reinterpret_cast<const uint8_t*>(garbage.data()), garbage.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("PNG data: "), std::string::npos) << r.error().message;
  EXPECT_GT(r.error().message.size(), std::string("PNG data: ").size());
}

TEST(PngTest, EmptyBufferIsAnError) {
  EXPECT_FALSE(decode_png(nullptr, 0).ok());
  const uint8_t one = 0x89;
  EXPECT_FALSE(decode_png(&one, 0).ok());
}

TEST(PngTest, TruncatedDataIsAnError) {
  const Result<std::vector<uint8_t>> bytes = encode_png(make_test_pattern(40, 40));
  ASSERT_TRUE(bytes.ok());
  for (size_t keep : {size_t{8}, size_t{30}, bytes->size() / 2, bytes->size() - 13}) {
    const Result<Image> r = decode_png(bytes->data(), keep);
    EXPECT_FALSE(r.ok()) << "kept " << keep << " of " << bytes->size() << " bytes";
  }
}

TEST(PngTest, OversizedHeaderIsRefusedBeforeAllocating) {
  // 20000 x 20000 RGBA would be 1.6 GB: the size check must come before any pixel allocation.
  const std::vector<uint8_t> png = png_with_header(20000, 20000);
  const Result<Image> r = decode_png(png.data(), png.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("20000x20000"), std::string::npos) << r.error().message;

  const std::vector<uint8_t> wide = png_with_header(static_cast<uint32_t>(kMaxImageDimension) + 1, 1);
  EXPECT_FALSE(decode_png(wide.data(), wide.size()).ok());
}

TEST(PngTest, GreyIsConvertedToRgba) {
  // 2x1 8-bit greyscale, pixels 0x40 and 0xc0, no gamma chunk (written by hand, not by us).
  const std::array<uint8_t, 68> grey = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
      0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x01, 0x08, 0x00, 0x00, 0x00, 0x00, 0xd1, 0x49, 0x20, 0x56, 0x00,
      0x00, 0x00, 0x0b, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x70, 0x38, 0x00, 0x00, 0x01, 0x43, 0x01,
      0x01, 0x05, 0x11, 0x77, 0x7c, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  const Result<Image> r = decode_png(grey.data(), grey.size());
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->width, 2);
  ASSERT_EQ(r->height, 1);
  EXPECT_EQ(r->rgba, (std::vector<uint8_t>{0x40, 0x40, 0x40, 0xff, 0xc0, 0xc0, 0xc0, 0xff}));
}

TEST(PngTest, MissingFileErrorNamesThePath) {
  const std::string path = output_path("image_test_does_not_exist.png");
  std::filesystem::remove(path);
  const Result<Image> r = read_png(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
}

TEST(PngTest, WritingABadImageIsAnError) {
  EXPECT_FALSE(write_png(output_path("image_test_empty.png"), Image()).ok());
  EXPECT_FALSE(encode_png(Image()).ok());
  Image short_buffer(4, 4);
  short_buffer.rgba.resize(10);
  EXPECT_FALSE(encode_png(short_buffer).ok());
  const Status unwritable = write_png("/nonexistent-directory/x.png", make_test_pattern(2, 2));
  ASSERT_FALSE(unwritable.ok());
  EXPECT_NE(unwritable.error().message.find("/nonexistent-directory/x.png"), std::string::npos);
}

// A 4x2 image whose red channel is 10 * (x + 4y) and green 200 - red, so every texel is distinct.
Image make_ramp() {
  Image image(4, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) {
      uint8_t* p = image.pixel(x, y);
      p[0] = static_cast<uint8_t>(10 * (x + 4 * y));
      p[1] = static_cast<uint8_t>(200 - p[0]);
      p[2] = 7;
      p[3] = 255;
    }
  return image;
}

float texel_centre(int i, int n) { return (static_cast<float>(i) + 0.5f) / static_cast<float>(n); }

TEST(SampleBilinearTest, TexelCentresReturnTexels) {
  const Image image = make_ramp();
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) {
      const glm::vec4 c = sample_bilinear(image, texel_centre(x, 4), texel_centre(y, 2));
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(c[k], static_cast<float>(image.pixel(x, y)[k]), 1e-3f) << x << "," << y;
    }
}

TEST(SampleBilinearTest, InterpolatesHalfwayBetweenCentres) {
  const Image image = make_ramp();
  // Between texels (1,0) and (2,0): s = 0.5, t at row 0's centre.
  EXPECT_NEAR(sample_bilinear(image, 0.5f, 0.25f).r, 15.0f, 1e-3f);
  // Between rows 0 and 1 at column 0: t = 0.5.
  EXPECT_NEAR(sample_bilinear(image, 0.125f, 0.5f).r, 20.0f, 1e-3f);
  // The middle of four texels (1,0) (2,0) (1,1) (2,1): mean of 10, 20, 50, 60.
  EXPECT_NEAR(sample_bilinear(image, 0.5f, 0.5f).r, 35.0f, 1e-3f);
  // A quarter of the way from (0,0) to (1,0).
  EXPECT_NEAR(sample_bilinear(image, 0.125f + 0.25f * 0.25f, 0.25f).r, 2.5f, 1e-3f);
}

TEST(SampleBilinearTest, ClampsToTheEdge) {
  const Image image = make_ramp();
  EXPECT_NEAR(sample_bilinear(image, 0.0f, 0.0f).r, 0.0f, 1e-3f);
  EXPECT_NEAR(sample_bilinear(image, 1.0f, 0.0f).r, 30.0f, 1e-3f);
  EXPECT_NEAR(sample_bilinear(image, 1.0f, 1.0f).r, 70.0f, 1e-3f);
  EXPECT_NEAR(sample_bilinear(image, -0.7f, 1.6f).r, 40.0f, 1e-3f);
  EXPECT_NEAR(sample_bilinear(image, 1e9f, -1e9f).r, 30.0f, 1e-3f);
}

TEST(SampleBilinearTest, PutPixelRoundsAndClamps) {
  Image image(1, 1);
  put_pixel(image, 0, 0, glm::vec4(12.49f, 12.5f, -3.0f, 300.0f));
  EXPECT_EQ(image.rgba, (std::vector<uint8_t>{12, 13, 0, 255}));
  // Sampling a texel centre and storing the result gives the texel back.
  const Image ramp = make_ramp();
  Image copy(4, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) put_pixel(copy, x, y, sample_bilinear(ramp, texel_centre(x, 4), texel_centre(y, 2)));
  EXPECT_EQ(copy.rgba, ramp.rgba);
}

TEST(MaskTest, CountsSetPixels) {
  Mask m(3, 2);
  EXPECT_EQ(m.count(), 0u);
  m.at(2, 1) = 1;
  m.at(0, 0) = 1;
  EXPECT_EQ(m.count(), 2u);
}

}  // namespace
}  // namespace envmap
