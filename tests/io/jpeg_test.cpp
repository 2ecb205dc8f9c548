// JPEG decoding through libjpeg-turbo, including hostile input: every truncation, garbage, headers that
// declare absurd sizes, random corruption. None may crash; the first three must be errors.
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <random>

#include "image_from_texels.h"
#include "io/jpeg.h"

namespace envmap::io {
namespace {

Image gradient(int w, int h) {
  return test::image_from_texels(w, h, [w, h](int x, int y) {
    return std::array<uint8_t, 4>{static_cast<uint8_t>(x * 255 / (w - 1)), static_cast<uint8_t>(y * 255 / (h - 1)), 128,
                                  255};
  });
}

std::vector<uint8_t> encoded(const Image& img, int quality = 95) {
  Result<std::vector<uint8_t>> bytes = encode_jpeg(img, quality);
  EXPECT_TRUE(bytes.ok());
  return bytes.ok() ? bytes.value() : std::vector<uint8_t>{};
}

// Offset of the baseline frame header's height field (SOF0: FF C0, length, precision, height, width).
size_t sof_height_offset(const std::vector<uint8_t>& jpeg) {
  for (size_t i = 0; i + 8 < jpeg.size(); ++i)
    if (jpeg[i] == 0xFF && jpeg[i + 1] == 0xC0) return i + 5;
  ADD_FAILURE() << "no SOF0 marker";
  return 0;
}

TEST(Jpeg, RoundTripsAnImageCloselyWithOpaqueAlpha) {
  const Image img = gradient(64, 48);
  const std::vector<uint8_t> bytes = encoded(img);
  Result<Image> back = decode_jpeg(bytes.data(), bytes.size(), "gradient.jpg");
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->width, 64);
  ASSERT_EQ(back->height, 48);
  int worst = 0;
  for (size_t i = 0; i < img.rgba.size(); ++i) {
    if (i % 4 == 3) {
      EXPECT_EQ(back->rgba[i], 255);
      continue;
    }
    worst = std::max(worst, std::abs(int(back->rgba[i]) - int(img.rgba[i])));
  }
  EXPECT_LE(worst, 12);
}

TEST(Jpeg, EveryTruncationIsAnErrorNamingTheSource) {
  const std::vector<uint8_t> bytes = encoded(gradient(32, 24));
  for (size_t n = 0; n < bytes.size(); ++n) {
    Result<Image> r = decode_jpeg(bytes.data(), n, "short.jpg");
    ASSERT_FALSE(r.ok()) << "a prefix of " << n << " of " << bytes.size() << " bytes decoded";
    EXPECT_EQ(r.error().message.rfind("short.jpg: ", 0), 0u) << r.error().message;
  }
}

TEST(Jpeg, GarbageIsAnError) {
  std::vector<uint8_t> junk = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x02, 0x13, 0x37, 0x00, 0x00};
  EXPECT_FALSE(decode_jpeg(junk.data(), junk.size()).ok());
  EXPECT_FALSE(decode_jpeg(nullptr, 0).ok());
  std::vector<uint8_t> text(100, 'a');
  EXPECT_FALSE(decode_jpeg(text.data(), text.size()).ok());
}

TEST(Jpeg, AbsurdDeclaredSizesAreRefusedBeforeAllocating) {
  std::vector<uint8_t> bytes = encoded(gradient(16, 16));
  const size_t at = sof_height_offset(bytes);
  for (auto [h, w] : {std::pair{20000, 16}, std::pair{16, 20000}, std::pair{65535, 65535}, std::pair{0, 16}}) {
    std::vector<uint8_t> patched = bytes;
    patched[at] = static_cast<uint8_t>(h >> 8);
    patched[at + 1] = static_cast<uint8_t>(h & 0xFF);
    patched[at + 2] = static_cast<uint8_t>(w >> 8);
    patched[at + 3] = static_cast<uint8_t>(w & 0xFF);
    Result<Image> r = decode_jpeg(patched.data(), patched.size(), "huge.jpg");
    ASSERT_FALSE(r.ok()) << w << "x" << h;
    EXPECT_NE(r.error().message.find("huge.jpg"), std::string::npos) << r.error().message;
  }
}

TEST(Jpeg, RandomCorruptionNeverCrashes) {
  const std::vector<uint8_t> bytes = encoded(gradient(40, 40));
  std::mt19937 rng(7);
  int errors = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> bad = bytes;
    for (int k = 0; k < 4; ++k) bad[rng() % bad.size()] = static_cast<uint8_t>(rng());
    Result<Image> r = decode_jpeg(bad.data(), bad.size());
    if (!r.ok()) {
      ++errors;
    } else {
      EXPECT_GT(r->width, 0);  // whatever decodes is a consistent image
      EXPECT_EQ(r->rgba.size(), static_cast<size_t>(r->width) * static_cast<size_t>(r->height) * 4);
    }
  }
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace envmap::io
