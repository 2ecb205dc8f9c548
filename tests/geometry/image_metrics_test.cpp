// Mask erosion, PSNR, max abs error and diff images on images whose answers are known by hand.
#include "geometry/image_metrics.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace envmap {
namespace {

Image solid(int w, int h, uint8_t r, uint8_t g, uint8_t b) {
  Image image(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = image.pixel(x, y);
      p[0] = r;
      p[1] = g;
      p[2] = b;
      p[3] = 255;
    }
  return image;
}

Mask full(int w, int h) {
  Mask m(w, h);
  std::fill(m.bits.begin(), m.bits.end(), uint8_t{1});
  return m;
}

// Rows of '#' and '.', for masks drawn in the test.
Mask parse(const std::vector<std::string>& rows) {
  Mask m(static_cast<int>(rows[0].size()), static_cast<int>(rows.size()));
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) m.at(x, y) = rows[static_cast<size_t>(y)][static_cast<size_t>(x)] == '#' ? 1 : 0;
  return m;
}

TEST(ErodeMaskTest, RemovesEveryPixelWithAnUnsetNeighbourIncludingDiagonals) {
  const Mask m = parse({
      ".......",
      ".#####.",
      ".#####.",
      ".####..",
      ".#####.",
      ".......",
  });
  const Mask expected = parse({
      ".......",
      ".......",
      "..##...",  // (4,2) goes because of its diagonal neighbour (5,3): the 8-neighbourhood
      "..##...",
      ".......",
      ".......",
  });
  EXPECT_EQ(erode_mask(m).bits, expected.bits);
}

TEST(ErodeMaskTest, TheImageBorderCountsAsUnset) {
  const Mask eroded = erode_mask(full(4, 3));
  EXPECT_EQ(eroded.bits, parse({"....", ".##.", "...."}).bits);
  EXPECT_EQ(erode_mask(full(2, 2)).count(), 0u);
  EXPECT_EQ(erode_mask(Mask()).count(), 0u);
}

TEST(ImageErrorTest, IdenticalImagesHaveInfinitePsnr) {
  const Image a = solid(8, 8, 10, 20, 30);
  const Result<ImageError> e = compare_images(a, a, full(8, 8));
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->psnr_db, std::numeric_limits<double>::infinity());
  EXPECT_EQ(e->mse, 0.0);
  EXPECT_EQ(e->max_abs_error, 0);
  EXPECT_EQ(e->pixel_count, 64u);
  EXPECT_EQ(e->worst_pixel, glm::ivec2(-1, -1));
}

TEST(ImageErrorTest, OnePixelOffByTenHasAKnownPsnr) {
  const Image ref = solid(10, 10, 100, 100, 100);
  Image img = ref;
  img.pixel(3, 7)[1] = 110;  // green of one pixel
  const Result<ImageError> e = compare_images(img, ref, full(10, 10));
  ASSERT_TRUE(e.ok());
  // MSE = 10^2 / (100 pixels * 3 channels); PSNR = 10 log10(255^2 / MSE) = 10 log10(195075) = 52.9020 dB.
  EXPECT_DOUBLE_EQ(e->mse, 100.0 / 300.0);
  EXPECT_NEAR(e->psnr_db, 52.90202, 1e-4);
  EXPECT_EQ(e->max_abs_error, 10);
  EXPECT_EQ(e->max_abs_per_channel, (std::array<int, 3>{0, 10, 0}));
  EXPECT_EQ(e->worst_pixel, glm::ivec2(3, 7));
  EXPECT_EQ(e->pixel_count, 100u);
}

TEST(ImageErrorTest, OnlyTheRegionAndOnlyRgbCount) {
  const Image ref = solid(6, 6, 50, 60, 70);
  Image img = ref;
  img.pixel(0, 0)[0] = 250;  // outside the region
  img.pixel(2, 2)[3] = 0;    // alpha: ignored
  img.pixel(3, 2)[2] = 67;   // inside: |67 - 70| = 3
  Mask region(6, 6);
  region.at(2, 2) = region.at(3, 2) = 1;
  const Result<ImageError> e = compare_images(img, ref, region);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->pixel_count, 2u);
  EXPECT_EQ(e->max_abs_error, 3);
  EXPECT_EQ(e->max_abs_per_channel, (std::array<int, 3>{0, 0, 3}));
  EXPECT_DOUBLE_EQ(e->mse, 9.0 / 6.0);
  EXPECT_NEAR(e->psnr_db, 10.0 * std::log10(255.0 * 255.0 / 1.5), 1e-9);
}

TEST(ImageErrorTest, CompareToReferenceErodesTheObjectMask) {
  const Image ref = solid(5, 5, 0, 0, 0);
  Image img = ref;
  img.pixel(1, 1)[0] = 200;  // on the mask's edge: eroded away
  img.pixel(2, 2)[0] = 4;    // the one pixel that survives erosion of a 3x3 block
  Mask object(5, 5);
  for (int y = 1; y <= 3; ++y)
    for (int x = 1; x <= 3; ++x) object.at(x, y) = 1;
  const Result<ImageError> e = compare_to_reference(img, ref, object);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->pixel_count, 1u);
  EXPECT_EQ(e->max_abs_error, 4);
  EXPECT_DOUBLE_EQ(e->mse, 16.0 / 3.0);
}

TEST(ImageErrorTest, MismatchesAndEmptyRegionsAreErrors) {
  const Image a = solid(4, 4, 1, 2, 3), b = solid(4, 5, 1, 2, 3);
  EXPECT_FALSE(compare_images(a, b, full(4, 4)).ok());
  EXPECT_FALSE(compare_images(a, a, full(4, 5)).ok());
  EXPECT_FALSE(compare_images(a, a, Mask(4, 4)).ok());  // nothing selected
  const Result<ImageError> eroded_away = compare_to_reference(a, a, parse({"##..", "##..", "....", "...."}));
  ASSERT_FALSE(eroded_away.ok());
  EXPECT_NE(eroded_away.error().message.find("no pixels"), std::string::npos);
  const Result<ImageError> mismatch = compare_to_reference(a, b, full(4, 4));
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.error().message.find("4x5"), std::string::npos) << mismatch.error().message;
}

TEST(ImageErrorTest, PsnrFromMse) {
  EXPECT_EQ(psnr_from_mse(0.0), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(psnr_from_mse(255.0 * 255.0), 0.0, 1e-12);
  EXPECT_NEAR(psnr_from_mse(65025.0 / 100.0), 20.0, 1e-12);
}

TEST(DiffImageTest, AmplifiesDifferencesInsideAndDimsTheRest) {
  const Image ref = solid(3, 1, 200, 100, 40);
  Image img = ref;
  img.pixel(0, 0)[0] = 190;  // |d| = 10 -> 80 at gain 8
  img.pixel(1, 0)[1] = 0;    // |d| = 100 -> clamped to 255
  Mask region(3, 1);
  region.at(0, 0) = region.at(1, 0) = 1;
  const Result<Image> d = diff_image(img, ref, region);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->pixel(0, 0)[0], 80);
  EXPECT_EQ(d->pixel(0, 0)[1], 0);
  EXPECT_EQ(d->pixel(1, 0)[1], 255);
  // Outside: the reference's luma (77*200 + 150*100 + 29*40) >> 8 = 31560 >> 8 = 123, at a quarter: 30.
  EXPECT_EQ(d->pixel(2, 0)[0], 30);
  EXPECT_EQ(d->pixel(2, 0)[1], 30);
  for (int x = 0; x < 3; ++x) EXPECT_EQ(d->pixel(x, 0)[3], 255);

  const Result<Image> whole = diff_image(img, ref, Mask(), 1);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(whole->pixel(0, 0)[0], 10);
  EXPECT_EQ(whole->pixel(2, 0)[0], 0);

  EXPECT_FALSE(diff_image(img, solid(2, 1, 0, 0, 0), Mask()).ok());
  EXPECT_FALSE(diff_image(img, ref, region, 0).ok());
  EXPECT_FALSE(diff_image(img, ref, Mask(2, 1)).ok());
}

}  // namespace
}  // namespace envmap
