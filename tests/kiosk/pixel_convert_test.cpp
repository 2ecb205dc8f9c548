#include <gtest/gtest.h>

#include "kiosk/pixel_convert.h"

using namespace envmap;
using namespace envmap::kiosk;

TEST(PixelConvert, PackedRgbOrders) {
  // One pixel, red = 10, green = 20, blue = 30, in each layout's byte order (stride with padding).
  const uint8_t xrgb[] = {30, 20, 10, 0, 9, 9}, xbgr[] = {10, 20, 30, 0}, rgb[] = {30, 20, 10}, bgr[] = {10, 20, 30};
  struct Case {
    PixelLayout l;
    const uint8_t* d;
    size_t n;
    size_t stride;
  } cases[] = {{PixelLayout::XRGB8888, xrgb, sizeof xrgb, 6},
               {PixelLayout::XBGR8888, xbgr, sizeof xbgr, 4},
               {PixelLayout::RGB888, rgb, sizeof rgb, 3},
               {PixelLayout::BGR888, bgr, sizeof bgr, 3}};
  for (const Case& c : cases) {
    Plane p{c.d, c.n, c.stride};
    Result<Image> img = convert_to_rgba(c.l, 1, 1, &p, 1);
    ASSERT_TRUE(img.ok()) << layout_name(c.l);
    EXPECT_EQ(img->pixel(0, 0)[0], 10) << layout_name(c.l);
    EXPECT_EQ(img->pixel(0, 0)[1], 20) << layout_name(c.l);
    EXPECT_EQ(img->pixel(0, 0)[2], 30) << layout_name(c.l);
    EXPECT_EQ(img->pixel(0, 0)[3], 255) << layout_name(c.l);
  }
}

TEST(PixelConvert, YuvGreyAndWhite) {
  // Y = 16 is black and Y = 235 white in limited range; U = V = 128 is no colour.
  const uint8_t yuyv[] = {16, 128, 235, 128};
  Plane p{yuyv, sizeof yuyv, 4};
  Result<Image> img = convert_to_rgba(PixelLayout::YUYV, 2, 1, &p, 1);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img->pixel(0, 0)[0], 0);
  EXPECT_EQ(img->pixel(1, 0)[1], 255);
  const uint8_t y[] = {235, 235, 235, 235}, uv[] = {128, 128};
  Plane nv12[2] = {{y, 4, 2}, {uv, 2, 2}};
  img = convert_to_rgba(PixelLayout::NV12, 2, 2, nv12, 2);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img->pixel(1, 1)[2], 255);
}

TEST(PixelConvert, ShortPlaneIsAnError) {
  const uint8_t d[8] = {};
  Plane p{d, sizeof d, 8};
  Result<Image> img = convert_to_rgba(PixelLayout::XRGB8888, 2, 2, &p, 1);
  ASSERT_FALSE(img.ok());
  EXPECT_NE(img.error().message.find("plane 0 too small"), std::string::npos);
}
