// CameraFaceFeeder with the fake source: the documented fisheye and single-face mappings, and
// captures only for faces in use.
#include <poll.h>

#include <cmath>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "kiosk/camera_face_feeder.h"
#include "kiosk/fake_camera_source.h"

using namespace envmap;
using namespace envmap::kiosk;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A colour that encodes a direction smoothly: r, g, b = 128 + 127 * (x, y, z).
glm::vec3 colour_of(glm::dvec3 d) { return glm::vec3(128.0 + 127.0 * d.x, 128.0 + 127.0 * d.y, 128.0 + 127.0 * d.z); }

// The image an ideal equidistant fisheye (looking up +Y, top towards +Z, right towards +X, 180°)
// takes of that colour-coded sky: the inverse of the documented model.
Image synthetic_fisheye(int w, int h) {
  Image img(w, h);
  const double radius = std::min(w, h) / 2.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double dx = x + 0.5 - w / 2.0, dy = y + 0.5 - h / 2.0;
      const double r = std::sqrt(dx * dx + dy * dy);
      const double theta = std::min(r / radius, 1.0) * kPi / 2.0;
      const double phi = std::atan2(dy, dx);
      // Camera (cx, cy, cz) = (d.x, -d.z, d.y).
      const glm::dvec3 d(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
      const glm::vec3 c = colour_of(d);
      put_pixel(img, x, y, glm::vec4(c, 255.0f));
    }
  }
  return img;
}

FaceImages blank_faces(int n) {
  FaceImages faces;
  for (Image& f : faces) f = Image(n, n);
  return faces;
}

CameraConfig fisheye() {
  CameraConfig c;
  c.mode = CameraMode::FisheyeUpperHemisphere;
  c.refresh_hz = 20;
  return c;
}

}  // namespace

TEST(CameraFaceFeeder, FedFacesByMode) {
  EXPECT_EQ(fed_faces(fisheye()).to_string(), "110111");  // all but -Y (bit 3)
  CameraConfig single;
  single.mode = CameraMode::SingleFace;
  single.faces = {CubeFace::PosZ};
  EXPECT_EQ(fed_faces(single).to_string(), "010000");
}

TEST(CameraFaceFeeder, UsedFacesFromAUvBuffer) {
  UvBuffer b;
  b.faces[face_index(CubeFace::PosY)].index_count = 3;
  b.faces[face_index(CubeFace::NegZ)].index_count = 6;
  EXPECT_EQ(used_faces(b).to_string(), "100100");
}

TEST(CameraFaceFeeder, FisheyeMapsTheUpperHemisphereToTheDocumentedFaces) {
  FakeCameraSource source(synthetic_fisheye(640, 480));
  CameraFaceFeeder feeder(fisheye(), source);
  feeder.set_used_faces(FaceMask().set());
  FaceImages faces = blank_faces(32);
  const FaceMask changed = feeder.map_capture(synthetic_fisheye(640, 480), faces);
  EXPECT_EQ(changed.to_string(), "110111");
  double worst = 0.0;
  for (CubeFace f : kAllCubeFaces) {
    const Image& face = faces[face_index(f)];
    const RowRange rows = fed_rows(CameraMode::FisheyeUpperHemisphere, f, 32);
    for (int j = 0; j < 32; ++j) {
      for (int i = 0; i < 32; ++i) {
        const uint8_t* p = face.pixel(i, j);
        if (f == CubeFace::NegY || j >= rows.end) {
          EXPECT_EQ(p[3], 0) << face_name(f) << " " << i << "," << j;  // untouched
          continue;
        }
        const glm::dvec3 d = glm::normalize(face_direction(f, glm::dvec2((i + 0.5) / 32, (j + 0.5) / 32)));
        const glm::vec3 want = colour_of(d);
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(p[k]) - double(want[k])));
      }
    }
  }
  // Bilinear resampling of a 640x480 capture: a few levels at most, except at the horizon ring.
  EXPECT_LT(worst, 6.0);
}

TEST(CameraFaceFeeder, SideFacesGetOnlyTheirUpperHalf) {
  EXPECT_EQ(fed_rows(CameraMode::FisheyeUpperHemisphere, CubeFace::PosX, 64).end, 32);
  EXPECT_EQ(fed_rows(CameraMode::FisheyeUpperHemisphere, CubeFace::PosY, 64).end, 64);
  // Face +X row 0 looks up (t = 0 is -ry/|rx| = -1, so ry > 0): the sky's green grows upwards.
  const glm::vec3 top = face_direction(CubeFace::PosX, glm::vec2(0.5f, 0.01f));
  EXPECT_GT(top.y, 0.9f);
}

TEST(CameraFaceFeeder, SingleFaceCentreSquare) {
  CameraConfig c;
  c.mode = CameraMode::SingleFace;
  c.faces = {CubeFace::PosZ};
  Image capture(8, 4);  // centre square is columns 2..5
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) put_pixel(capture, x, y, glm::vec4(x * 30.0f, y * 60.0f, 0.0f, 255.0f));
  FakeCameraSource source(capture);
  CameraFaceFeeder feeder(c, source);
  feeder.set_used_faces(FaceMask().set());
  FaceImages faces = blank_faces(4);
  EXPECT_EQ(feeder.map_capture(capture, faces).to_string(), "010000");
  const Image& f = faces[face_index(CubeFace::PosZ)];
  EXPECT_EQ(f.pixel(0, 0)[0], 60);   // capture column 2
  EXPECT_EQ(f.pixel(3, 3)[0], 150);  // capture column 5
  EXPECT_EQ(f.pixel(0, 3)[1], 180);  // row 3: image row 0 is face row 0
}

TEST(CameraFaceFeeder, NoCaptureWhenNoFedFaceIsUsed) {
  FakeCameraSource source(synthetic_fisheye(64, 64));
  CameraFaceFeeder feeder(fisheye(), source);
  ASSERT_TRUE(feeder.start().ok());
  feeder.set_used_faces(FaceMask().set(face_index(CubeFace::NegY)));  // only -Y is visible
  ASSERT_TRUE(feeder.on_refresh_tick().ok());
  EXPECT_EQ(source.captures(), 0u);
  EXPECT_EQ(feeder.stats().ticks_skipped_unused, 1u);
}

TEST(CameraFaceFeeder, FramesUpdateOnlyUsedFacesThroughThePollableFd) {
  FakeCameraSource source(synthetic_fisheye(64, 64));
  CameraFaceFeeder feeder(fisheye(), source);
  ASSERT_TRUE(feeder.start().ok());
  feeder.set_used_faces(FaceMask().set(face_index(CubeFace::PosY)).set(face_index(CubeFace::NegY)));
  FaceImages faces = blank_faces(16);
  FaceMask changed;
  // The 20 Hz timer ticks, the fake completes the capture, the next dispatch maps it.
  for (int i = 0; i < 20 && changed.none(); ++i) {
    pollfd p{feeder.fd(), POLLIN, 0};
    ASSERT_EQ(poll(&p, 1, 1000), 1);
    Result<FaceMask> r = feeder.dispatch(faces);
    ASSERT_TRUE(r.ok()) << r.error().message;
    changed = r.value();
  }
  EXPECT_EQ(changed.to_string(), "000100");  // +Y only: -Y is used but not fed, the rest unused
  EXPECT_GE(source.captures(), 1u);
  EXPECT_EQ(faces[face_index(CubeFace::PosX)].pixel(0, 0)[3], 0);
}
