#include <gtest/gtest.h>

#include "io/equirect.h"
#include "io_test_support.h"

namespace envmap::io {
namespace {

using namespace testing;

void expect_near(glm::dvec3 a, glm::dvec3 b) {
  EXPECT_NEAR(a.x, b.x, 1e-12);
  EXPECT_NEAR(a.y, b.y, 1e-12);
  EXPECT_NEAR(a.z, b.z, 1e-12);
}

TEST(Equirect, DocumentedLandmarks) {
  expect_near(equirect_direction({0.5, 0.5}), {0, 0, -1});  // the centre looks along -Z
  expect_near(equirect_direction({0.75, 0.5}), {1, 0, 0});  // a quarter to the right: +X
  expect_near(equirect_direction({0.25, 0.5}), {-1, 0, 0});
  expect_near(equirect_direction({0.0, 0.5}), {0, 0, 1});  // the edges meet at +Z
  expect_near(equirect_direction({0.3, 0.0}), {0, 1, 0});  // the top row is +Y
  expect_near(equirect_direction({0.3, 1.0}), {0, -1, 0});
}

TEST(Equirect, UvIsTheInverseOfDirection) {
  for (double u = 0.0; u < 1.0; u += 0.0625)
    for (double v = 0.03125; v < 1.0; v += 0.0625) {
      const glm::dvec2 back = equirect_uv(equirect_direction({u, v}) * 3.0);  // any length
      EXPECT_NEAR(back.x, u, 1e-12) << u << "," << v;
      EXPECT_NEAR(back.y, v, 1e-12) << u << "," << v;
    }
  EXPECT_DOUBLE_EQ(equirect_uv({0, 0, 1}).x, 0.0);  // lon = pi goes to the left edge, never u = 1
  EXPECT_DOUBLE_EQ(equirect_uv({0, 2, 0}).y, 0.0);
}

TEST(Equirect, SamplingWrapsAcrossTheMeridianAndClampsAtThePoles) {
  Image p(8, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) {
      uint8_t* px = p.pixel(x, y);
      px[0] = x == 0 ? 200 : 0;
      px[2] = x == 7 ? 100 : 0;
      px[1] = static_cast<uint8_t>(y * 50);
      px[3] = 255;
    }
  const glm::vec4 seam = sample_equirect(p, {0.0, 0.5});  // halfway between column 7 and column 0
  EXPECT_FLOAT_EQ(seam.r, 100.0f);
  EXPECT_FLOAT_EQ(seam.b, 50.0f);
  EXPECT_FLOAT_EQ(sample_equirect(p, {0.5, 0.0}).g, 0.0f);    // above the top row's centre: the top row
  EXPECT_FLOAT_EQ(sample_equirect(p, {0.5, 1.0}).g, 150.0f);  // below the bottom row's centre
}

// A panorama whose every pixel holds the direction of its centre, resampled to faces: each face texel
// must hold its own direction (face_direction of its centre) within a fraction of a face texel.
TEST(Equirect, FacesSeeTheDirectionsThePanoramaEncodes) {
  constexpr int H = 256, N = 32;
  Image pano(2 * H, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < 2 * H; ++x) put_direction(pano, x, y, equirect_direction({(x + 0.5) / (2 * H), (y + 0.5) / H}));
  Result<FaceImages> faces = faces_from_equirect(pano, N);
  ASSERT_TRUE(faces.ok()) << faces.error().message;
  const double texel_deg = 90.0 / N;
  double worst = 0.0;
  for (CubeFace f : kAllCubeFaces) {
    const Image& face = faces.value()[static_cast<size_t>(face_index(f))];
    ASSERT_EQ(face.width, N);
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        const double a =
            angle_deg(get_direction(face, i, j), face_direction(f, glm::dvec2((i + 0.5) / N, (j + 0.5) / N)));
        worst = std::max(worst, a);
        ASSERT_LT(a, 0.5 * texel_deg) << face_name(f) << " texel " << i << "," << j;
      }
  }
  RecordProperty("worst_angle_deg", std::to_string(worst));
}

TEST(Equirect, DefaultFaceSizeKeepsTheResolution) {
  EXPECT_EQ(equirect_face_size(Image(1024, 512)), 256);
  EXPECT_EQ(equirect_face_size(Image(2, 1)), 1);
}

TEST(Equirect, RefusesBadInput) {
  Result<FaceImages> square = faces_from_equirect(Image(64, 64), 16);
  ASSERT_FALSE(square.ok());
  EXPECT_NE(square.error().message.find("64x64"), std::string::npos) << square.error().message;
  EXPECT_NE(square.error().message.find("2:1"), std::string::npos) << square.error().message;
  EXPECT_FALSE(faces_from_equirect(Image(), 16).ok());
  EXPECT_FALSE(faces_from_equirect(Image(64, 32), 0).ok());
  EXPECT_FALSE(faces_from_equirect(Image(64, 32), kMaxFaceSize + 1).ok());
  Image inconsistent(64, 32);
  inconsistent.rgba.resize(12);
  EXPECT_FALSE(faces_from_equirect(inconsistent, 16).ok());
}

}  // namespace
}  // namespace envmap::io
