// The FBO capture of the room (the paper's way) against the CPU's render_cube_faces (one traced ray per
// texel centre): the same six faces up to the rasteriser's filtering precision, for the default room,
// for faces smaller than the walls, and for an off-centre capture in a non-cube room (where every face
// sees parts of several walls, and the wall edges cross the faces). The thresholds are what llvmpipe
// gives (EGL surfaceless and OSMesa alike, Mesa 22.3.6): the default room exact (max abs 0), the others
// within one level (60.81 and 61.38 dB measured, held to 59); a GPU with coarser filtering weights
// would need its own figures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "geometry/image_metrics.h"
#include "geometry/scene.h"
#include "gl/room_capture.h"
#include "gl_test_support.h"

namespace envmap::gl {
namespace {

struct FaceDiff {
  double psnr_db;
  int max_abs;
};

FaceDiff compare(const Image& a, const Image& b) {
  double sq = 0.0;
  int worst = 0;
  size_t count = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    if (i % 4 == 3) continue;
    const int d = std::abs(int(a.rgba[i]) - int(b.rgba[i]));
    worst = std::max(worst, d);
    sq += double(d) * d;
    ++count;
  }
  const double mse = sq / double(count);
  return {mse == 0.0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse), worst};
}

class RoomCapture : public ::testing::TestWithParam<const char*> {
 protected:
  void expect_matches_cpu(const Scene& scene, int face_size, double min_psnr_db, int max_abs) {
    ENVMAP_CONTEXT_OR_SKIP(ctx, GetParam());
    Result<CubeFaces> gl_faces = capture_room_faces(*ctx, scene, face_size);
    ASSERT_TRUE(gl_faces.ok()) << gl_faces.error().message;
    const std::array<Image, 6> cpu = render_cube_faces(scene, face_size);
    double worst_psnr = 99.0;
    int worst_abs = 0;
    for (CubeFace f : kAllCubeFaces) {
      const Image& g = gl_faces.value()[static_cast<size_t>(face_index(f))];
      const Image& c = cpu[static_cast<size_t>(face_index(f))];
      ASSERT_EQ(g.width, face_size);
      ASSERT_EQ(g.height, face_size);
      const FaceDiff d = compare(g, c);
      worst_psnr = std::min(worst_psnr, d.psnr_db);
      worst_abs = std::max(worst_abs, d.max_abs);
      EXPECT_GT(d.psnr_db, min_psnr_db) << "face " << face_name(f) << " max_abs " << d.max_abs;
      EXPECT_LE(d.max_abs, max_abs) << "face " << face_name(f);
      if (d.psnr_db <= min_psnr_db || d.max_abs > max_abs) {
        const std::string base =
            std::string(ENVMAP_TEST_OUTPUT_DIR) + "/room_capture_" + GetParam() + "_" + std::to_string(face_index(f));
        std::filesystem::create_directories(ENVMAP_TEST_OUTPUT_DIR);
        (void)write_png(base + "_gl.png", g);
        (void)write_png(base + "_cpu.png", c);
      }
    }
    RecordProperty("worst_psnr_db", std::to_string(worst_psnr));
    RecordProperty("worst_max_abs", std::to_string(worst_abs));
    std::fprintf(stderr, "[room-capture] %s face %d: worst PSNR %.2f dB (99: exact), worst max abs %d\n", GetParam(),
                 face_size, worst_psnr, worst_abs);
  }
};

TEST_P(RoomCapture, DefaultRoomMatchesTheCpuFacesAndTheWalls) {
  const Scene scene = make_default_scene(64);
  expect_matches_cpu(scene, 64, 98.0, 0);  // exact: every channel of every texel (measured: exact)
}

TEST_P(RoomCapture, FacesSmallerThanTheWallsMatch) {
  const Scene scene = make_default_scene(96);
  expect_matches_cpu(scene, 40, 59.0, 1);  // measured 60.81 dB, max abs 1
}

TEST_P(RoomCapture, OffCentreCaptureInABoxRoomMatches) {
  Scene scene = make_default_scene(64);
  scene.room.min = {-6.0f, -3.0f, -5.0f};
  scene.room.max = {4.0f, 5.0f, 9.0f};
  scene.room.capture_centre = {0.7f, -0.4f, 1.3f};
  expect_matches_cpu(scene, 48, 59.0, 1);  // measured 61.38 dB, max abs 1
}

// A re-capture of some faces renders exactly those, as the six-face capture renders them, and leaves
// the others as the caller had them.
TEST_P(RoomCapture, RecapturesOnlyTheRequestedFaces) {
  ENVMAP_CONTEXT_OR_SKIP(ctx, GetParam());
  Scene scene = make_default_scene(32);
  Result<CubeFaces> before = capture_room_faces(*ctx, scene, 32);
  ASSERT_TRUE(before.ok()) << before.error().message;
  // Repaint the +Y wall: in the centred cube room only the +Y face sees it.
  for (size_t i = 0; i < scene.walls[2].rgba.size(); i += 4)
    scene.walls[2].rgba[i] = static_cast<uint8_t>(255 - scene.walls[2].rgba[i]);
  Result<CubeFaces> after = capture_room_faces(*ctx, scene, 32);
  ASSERT_TRUE(after.ok());
  ASSERT_NE(after.value()[2].rgba, before.value()[2].rgba);

  CubeFaces faces = before.value();
  faces[4] = Image(3, 3);  // a face outside the mask stays exactly as it is, whatever it holds
  const FaceMask plus_y = FaceMask().set(face_index(CubeFace::PosY));
  ASSERT_TRUE(capture_room_faces(*ctx, scene, 32, plus_y, faces).ok());
  EXPECT_EQ(faces[2].rgba, after.value()[2].rgba) << "the requested face, as the full capture renders it";
  for (size_t i : {0u, 1u, 3u, 5u}) EXPECT_EQ(faces[i].rgba, before.value()[i].rgba) << "face " << i << " untouched";
  EXPECT_EQ(faces[4].width, 3);

  const CubeFaces kept = faces;
  EXPECT_TRUE(capture_room_faces(*ctx, scene, 32, FaceMask(), faces).ok());
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(faces[i].rgba, kept[i].rgba) << "an empty mask renders nothing";
  EXPECT_FALSE(capture_room_faces(*ctx, scene, 0, plus_y, faces).ok());
  EXPECT_EQ(faces[2].rgba, kept[2].rgba) << "a refused capture changes nothing";
}

TEST_P(RoomCapture, RefusesBadFaceSizes) {
  ENVMAP_CONTEXT_OR_SKIP(ctx, GetParam());
  const Scene scene = make_default_scene(8);
  EXPECT_FALSE(capture_room_faces(*ctx, scene, 0).ok());
  EXPECT_FALSE(capture_room_faces(*ctx, scene, 100000).ok());
}

INSTANTIATE_TEST_SUITE_P(Backends, RoomCapture, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

// The projection itself, no GL: a direction's clip coordinates divide to the table's (sc, tc)/|ma|.
TEST(CubeFaceViewProjection, MapsDirectionsToTheTable) {
  const glm::vec3 c(0.5f, -1.0f, 2.0f);
  for (CubeFace f : kAllCubeFaces) {
    const glm::mat4 m = cube_face_view_projection(f, c, 0.1f, 100.0f);
    for (glm::vec2 st : {glm::vec2(0.1f, 0.2f), glm::vec2(0.9f, 0.4f), glm::vec2(0.5f, 0.5f)}) {
      const glm::vec3 d = face_direction(f, st) * 3.0f;
      const glm::vec4 clip = m * glm::vec4(c + d, 1.0f);
      EXPECT_NEAR(clip.w, 3.0f, 1e-5f);
      EXPECT_NEAR((clip.x / clip.w + 1.0f) * 0.5f, st.x, 1e-5f) << face_name(f);
      EXPECT_NEAR((clip.y / clip.w + 1.0f) * 0.5f, st.y, 1e-5f) << face_name(f);
      EXPECT_GT(clip.z / clip.w, -1.0f);
      EXPECT_LT(clip.z / clip.w, 1.0f);
    }
  }
}

}  // namespace
}  // namespace envmap::gl
