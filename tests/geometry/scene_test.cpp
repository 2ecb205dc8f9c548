// The built-in test scene: walls, their parametrisation, the cube faces seen from the capture centre
// and the camera.
#include "geometry/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/trigonometric.hpp>

namespace envmap {
namespace {

// The texture's pixel (x, y) taken from (f(x, y)) of the source: flips and rotations of square images.
template <class F>
Image remap(const Image& src, F f) {
  Image out(src.width, src.height);
  for (int y = 0; y < src.height; ++y)
    for (int x = 0; x < src.width; ++x) {
      const glm::ivec2 from = f(x, y);
      const uint8_t* p = src.pixel(from.x, from.y);
      std::copy(p, p + 4, out.pixel(x, y));
    }
  return out;
}

// Fraction of pixels whose colour differs noticeably: a robust "these images are not alike".
double fraction_different(const Image& a, const Image& b) {
  size_t differ = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) {
    int d = 0;
    for (size_t c = 0; c < 3; ++c)
      d = std::max(d, std::abs(static_cast<int>(a.rgba[i + c]) - static_cast<int>(b.rgba[i + c])));
    if (d > 24) ++differ;
  }
  return static_cast<double>(differ) / static_cast<double>(a.rgba.size() / 4);
}

glm::vec3 mean_colour(const Image& image) {
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < image.rgba.size(); i += 4)
    sum += glm::dvec3(image.rgba[i], image.rgba[i + 1], image.rgba[i + 2]);
  return glm::vec3(sum / static_cast<double>(image.rgba.size() / 4));
}

TEST(WallTextureTest, WallsArePairwiseDistinct) {
  const std::array<Image, 6> walls = make_wall_textures(96);
  for (int a = 0; a < 6; ++a)
    for (int b = a + 1; b < 6; ++b) {
      const std::string what = std::string(face_name(kAllCubeFaces[static_cast<size_t>(a)])) + " vs " +
                               std::string(face_name(kAllCubeFaces[static_cast<size_t>(b)]));
      EXPECT_GT(fraction_different(walls[static_cast<size_t>(a)], walls[static_cast<size_t>(b)]), 0.5) << what;
      // Distinct base colours, not only distinct patterns: a wall is told apart by its colour alone.
      const glm::vec3 mean_a = mean_colour(walls[static_cast<size_t>(a)]);
      const glm::vec3 mean_b = mean_colour(walls[static_cast<size_t>(b)]);
      EXPECT_GT(glm::length(mean_a - mean_b), 40.0f) << what;
    }
}

TEST(WallTextureTest, EveryWallIsAsymmetric) {
  for (CubeFace f : kAllCubeFaces) {
    const Image wall = make_wall_texture(f, 96);
    const int n = wall.width - 1;
    const std::array<std::pair<const char*, Image>, 6> variants = {{
        {"mirrored left-right", remap(wall, [n](int x, int y) { return glm::ivec2(n - x, y); })},
        {"mirrored top-bottom", remap(wall, [n](int x, int y) { return glm::ivec2(x, n - y); })},
        {"transposed", remap(wall, [](int x, int y) { return glm::ivec2(y, x); })},
        {"rotated 90", remap(wall, [n](int x, int y) { return glm::ivec2(y, n - x); })},
        {"rotated 180", remap(wall, [n](int x, int y) { return glm::ivec2(n - x, n - y); })},
        {"rotated 270", remap(wall, [n](int x, int y) { return glm::ivec2(n - y, x); })},
    }};
    for (const auto& [name, variant] : variants)
      EXPECT_GT(fraction_different(wall, variant), 0.05) << face_name(f) << " " << name;
  }
}

TEST(WallTextureTest, SizesAndAlpha) {
  const Image wall = make_wall_texture(CubeFace::NegY, 17);
  ASSERT_EQ(wall.width, 17);
  ASSERT_EQ(wall.height, 17);
  for (size_t i = 3; i < wall.rgba.size(); i += 4) ASSERT_EQ(wall.rgba[i], 255);
  EXPECT_EQ(make_wall_texture(CubeFace::PosZ, 1).rgba.size(), 4u);
}

TEST(RoomTest, ValidatesItsShape) {
  EXPECT_TRUE(validate_room(Room{}).ok());
  Room flat;
  flat.max.y = flat.min.y;
  EXPECT_FALSE(validate_room(flat).ok());
  Room outside;
  outside.capture_centre = glm::vec3(0.0f, 6.0f, 0.0f);
  EXPECT_FALSE(validate_room(outside).ok());
  Room nan;
  nan.min.x = std::nanf("");
  EXPECT_FALSE(validate_room(nan).ok());
}

TEST(RoomTest, FromTheCentreTheWallIsTheCubeFace) {
  const Room room;
  // One direction inside each face, then ties on edges and corners (the tie rule decides).
  const glm::vec3 dirs[] = {{1, 0.2f, -0.3f},     {-2, 1, 1}, {0.1f, 3, 0.2f}, {0.4f, -1, 0.9f}, {0.3f, 0.2f, 1},
                            {-0.5f, 0.5f, -0.6f}, {1, 1, 1},  {1, 1, 0},       {0, 1, 1},        {0, 0, -1}};
  for (const glm::vec3& d : dirs) {
    const WallHit hit = intersect_room(room, room.capture_centre, d);
    EXPECT_EQ(hit.wall, select_face(d)) << d.x << " " << d.y << " " << d.z;
    const glm::vec2 st = face_st(select_face(d), d);
    EXPECT_NEAR(hit.st.x, st.x, 1e-6f);
    EXPECT_NEAR(hit.st.y, st.y, 1e-6f);
    EXPECT_NEAR(hit.distance, 5.0f / std::fmax(std::fabs(d.x), std::fmax(std::fabs(d.y), std::fabs(d.z))), 1e-5f);
  }
}

TEST(RoomTest, OffCentreRaysAreExactAndFinite) {
  Room room;
  room.min = glm::vec3(-2.0f, -1.0f, -4.0f);
  room.max = glm::vec3(6.0f, 3.0f, 4.0f);
  // From (1, 2, 0) straight along +x: wall +X at (6, 2, 0). On wall +X, s = (-qz + 1)/2 = 0.5 and
  // t = (-qy + 1)/2 with qy = (2 - 1)/2 = 0.5, so t = 0.25.
  WallHit hit = intersect_room(room, {1.0f, 2.0f, 0.0f}, {1.0f, 0.0f, 0.0f});
  EXPECT_EQ(hit.wall, CubeFace::PosX);
  EXPECT_FLOAT_EQ(hit.distance, 5.0f);
  EXPECT_FLOAT_EQ(hit.st.x, 0.5f);
  EXPECT_FLOAT_EQ(hit.st.y, 0.25f);
  // Axis-parallel rays in every direction, and from points on the walls themselves.
  for (CubeFace f : kAllCubeFaces) {
    glm::vec3 d(0.0f);
    d[face_axis(f)] = face_is_positive(f) ? 1.0f : -1.0f;
    for (const glm::vec3& o : {glm::vec3(1.0f, 2.0f, 0.0f), room.min, room.max, glm::vec3(6.0f, -1.0f, 0.0f)}) {
      hit = intersect_room(room, o, d);
      EXPECT_TRUE(std::isfinite(hit.distance) && std::isfinite(hit.st.x) && std::isfinite(hit.st.y));
      EXPECT_GE(hit.distance, 0.0f);
      EXPECT_TRUE(hit.st.x >= 0.0f && hit.st.x <= 1.0f && hit.st.y >= 0.0f && hit.st.y <= 1.0f);
    }
  }
}

TEST(SceneTest, CubeFacesOfTheDefaultRoomAreTheWalls) {
  const Scene scene = make_default_scene(64);
  ASSERT_TRUE(validate_scene(scene).ok());
  const std::array<Image, 6> faces = render_cube_faces(scene, 64);
  for (CubeFace f : kAllCubeFaces) {
    const size_t i = static_cast<size_t>(face_index(f));
    EXPECT_EQ(faces[i].rgba, scene.walls[i].rgba) << face_name(f);
  }
}

TEST(SceneTest, CubeFacesAtTheDefaultWallSizeAreTheWalls) {
  const Scene scene = make_default_scene();
  const std::array<Image, 6> faces = render_cube_faces(scene, kDefaultWallSize);
  for (CubeFace f : kAllCubeFaces) {
    const size_t i = static_cast<size_t>(face_index(f));
    EXPECT_EQ(faces[i].rgba, scene.walls[i].rgba) << face_name(f);
  }
}

TEST(SceneTest, OffCentreCaptureSeesParallax) {
  Scene scene = make_default_scene(64);
  scene.room.capture_centre = glm::vec3(2.0f, 0.0f, 0.0f);
  ASSERT_TRUE(validate_scene(scene).ok());
  const std::array<Image, 6> faces = render_cube_faces(scene, 64);
  // Close to wall +X it fills more than its cube face: the face shows only the wall's middle.
  EXPECT_NE(faces[0].rgba, scene.walls[0].rgba);
  // Looking straight at +X from (2, 0, 0) still hits the wall's centre.
  const glm::vec4 centre = trace_walls(scene, scene.room.capture_centre, {1.0f, 0.0f, 0.0f});
  const glm::vec4 expected = sample_bilinear(scene.walls[0], 0.5f, 0.5f);
  EXPECT_NEAR(centre.r, expected.r, 1e-3f);
}

TEST(SceneTest, ValidationCatchesBadMirrors) {
  Scene scene = make_default_scene(8);
  EXPECT_TRUE(validate_scene(scene).ok());
  scene.mirror = MirrorSphere{glm::vec3(4.5f, 0.0f, 0.0f), 1.0f};
  EXPECT_FALSE(validate_scene(scene).ok());
  scene.mirror = MirrorSphere{glm::vec3(0.0f), 0.0f};
  EXPECT_FALSE(validate_scene(scene).ok());
  scene.mirror = MirrorMesh{};
  EXPECT_FALSE(validate_scene(scene).ok());  // no triangles
  scene.mirror = MirrorSphere{};
  scene.walls[3] = Image();
  EXPECT_FALSE(validate_scene(scene).ok());
}

TEST(CameraTest, DefaultPoseIsDocumented) {
  const Pose pose;
  EXPECT_EQ(pose.eye, glm::vec3(0.6f, 1.2f, 3.2f));
  EXPECT_EQ(pose.target, glm::vec3(0.0f));
  EXPECT_EQ(pose.width, 512);
  EXPECT_EQ(pose.height, 512);
  EXPECT_TRUE(validate_pose(pose).ok());
}

TEST(CameraTest, RejectsBadPoses) {
  Pose p;
  p.target = p.eye;
  EXPECT_FALSE(validate_pose(p).ok());
  p = Pose{};
  p.up = glm::normalize(p.target - p.eye);
  EXPECT_FALSE(validate_pose(p).ok());
  p = Pose{};
  p.vfov_deg = 180.0f;
  EXPECT_FALSE(validate_pose(p).ok());
  p = Pose{};
  p.width = 0;
  EXPECT_FALSE(validate_pose(p).ok());
  p = Pose{};
  p.eye.x = std::nanf("");
  EXPECT_FALSE(Camera::from_pose(p).ok());
}

// The tolerances SPEC.md §5.6 documents for a camera built in binary32, each refused with a message
// that says which, and the edges just inside them accepted.
TEST(CameraTest, TheSinglePrecisionTolerancesOfSpecSection5_6) {
  auto message = [](const Pose& p) {
    Status s = validate_pose(p);
    return s ? std::string("ok") : s.error().message;
  };
  Pose p;
  p.eye = p.target + glm::vec3(0.0f, 0.0f, 1e-30f);  // distinct floats, but the squared distance underflows
  EXPECT_NE(message(p).find("coincide"), std::string::npos) << message(p);
  p.eye = p.target + glm::vec3(0.0f, 0.0f, 1e-18f);
  EXPECT_EQ(message(p), "ok");
  p = Pose{};
  p.eye = glm::vec3(1e38f, 0.0f, 0.0f);  // the squared distance overflows
  EXPECT_NE(message(p).find("too far apart"), std::string::npos) << message(p);
  p.eye = glm::vec3(1e18f, 0.0f, 0.0f);
  EXPECT_EQ(message(p), "ok");
  p = Pose{};
  p.up = glm::vec3(0.0f, 1e-40f, 0.0f);  // a denormal up: lost in the cross product
  EXPECT_NE(message(p).find("parallel"), std::string::npos) << message(p);
  p.up = glm::vec3(0.0f, 1e-18f, 0.0f);
  EXPECT_EQ(message(p), "ok");
}

TEST(CameraTest, RowZeroIsTheTopAndTheCentreRayLooksAtTheTarget) {
  Pose pose;
  pose.width = 201;  // odd sizes: a pixel centre lies on the optical axis
  pose.height = 101;
  const Result<Camera> camera = Camera::from_pose(pose);
  ASSERT_TRUE(camera.ok());
  const glm::vec3 forward = glm::normalize(pose.target - pose.eye);
  const Ray centre = camera->ray(100, 50);
  EXPECT_NEAR(glm::dot(centre.direction, forward), 1.0f, 1e-6f);
  EXPECT_EQ(centre.origin, pose.eye);
  // Top row points further up than the bottom row; left column further left (-x here) than right.
  EXPECT_GT(camera->ray(100, 0).direction.y, camera->ray(100, 100).direction.y);
  EXPECT_LT(camera->ray(0, 50).direction.x, camera->ray(200, 50).direction.x);
  // The vertical field of view spans the image height (pixel centres are half a pixel inside).
  const float half = glm::radians(pose.vfov_deg) * 0.5f;
  const float top_angle = std::acos(glm::dot(camera->ray(100, 0).direction, forward));
  EXPECT_NEAR(std::tan(top_angle), std::tan(half) * (1.0f - 1.0f / 101.0f), 1e-5f);
}

TEST(CameraTest, MatricesProjectEachRayOntoItsPixelCentre) {
  Pose pose;
  pose.width = 320;
  pose.height = 200;
  const Result<Camera> camera = Camera::from_pose(pose);
  ASSERT_TRUE(camera.ok());
  const glm::mat4 vp = camera->projection_matrix(0.1f, 100.0f) * camera->view_matrix();
  for (const glm::ivec2 px : {glm::ivec2(0, 0), glm::ivec2(319, 0), glm::ivec2(17, 150), glm::ivec2(319, 199)}) {
    const Ray ray = camera->ray(px.x, px.y);
    const glm::vec4 clip = vp * glm::vec4(ray.origin + 3.0f * ray.direction, 1.0f);
    const float ndc_x = clip.x / clip.w, ndc_y = clip.y / clip.w;
    // GL's window coordinates have y up: row 0 of the image is the top of the window.
    const float win_x = (ndc_x + 1.0f) * 0.5f * 320.0f, win_y_down = (1.0f - ndc_y) * 0.5f * 200.0f;
    EXPECT_NEAR(win_x, static_cast<float>(px.x) + 0.5f, 1e-3f);
    EXPECT_NEAR(win_y_down, static_cast<float>(px.y) + 0.5f, 1e-3f);
  }
}

}  // namespace
}  // namespace envmap
