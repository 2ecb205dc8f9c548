// SceneState's record of what changed in the environment, which RenderService::sync turns into a
// whole upload or a refresh of some faces: a camera's face updates are reported face by face since
// any earlier generation, and a new room, a new upload, every face, or an unknown generation is the
// whole environment. A refused update changes nothing.
#include <gtest/gtest.h>

#include "server/scene_state.h"

namespace envmap::server {
namespace {

namespace p = protocol;

constexpr int kFace = 8;

FaceMask only(CubeFace f) { return FaceMask().set(static_cast<size_t>(face_index(f))); }

// The scene's faces with face f painted one colour.
gl::CubeFaces painted(const SceneState& scene, CubeFace f, uint8_t value) {
  gl::CubeFaces faces = scene.faces();
  for (uint8_t& b : faces[static_cast<size_t>(face_index(f))].rgba) b = value;
  return faces;
}

class SceneStateChanges : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(scene_.load_default().ok()); }
  SceneState scene_{SceneConfig{.face_size = kFace, .sphere_triangles = 200}};
};

TEST_F(SceneStateChanges, AnUnknownGenerationIsTheWholeEnvironment) {
  EXPECT_TRUE(scene_.environment_changes_since(~uint64_t{0}).whole);
  EXPECT_TRUE(scene_.environment_changes_since(scene_.environment_generation() + 1).whole);
  const SceneState::EnvironmentChanges none = scene_.environment_changes_since(scene_.environment_generation());
  EXPECT_FALSE(none.whole);
  EXPECT_TRUE(none.faces.none());
}

TEST_F(SceneStateChanges, FaceUpdatesAreReportedFaceByFace) {
  const uint64_t start = scene_.environment_generation();
  ASSERT_TRUE(scene_.update_faces(painted(scene_, CubeFace::PosY, 200), only(CubeFace::PosY)).ok());
  const uint64_t after_y = scene_.environment_generation();
  EXPECT_GT(after_y, start);
  EXPECT_EQ(scene_.faces()[2].rgba[0], 200);
  EXPECT_EQ(scene_.scene().walls[2].rgba, scene_.faces()[2].rgba) << "the reference sees the new face";
  ASSERT_TRUE(scene_.update_faces(painted(scene_, CubeFace::PosX, 100), only(CubeFace::PosX)).ok());

  const SceneState::EnvironmentChanges both = scene_.environment_changes_since(start);
  EXPECT_FALSE(both.whole);
  EXPECT_EQ(both.faces, only(CubeFace::PosY) | only(CubeFace::PosX));
  const SceneState::EnvironmentChanges last = scene_.environment_changes_since(after_y);
  EXPECT_FALSE(last.whole);
  EXPECT_EQ(last.faces, only(CubeFace::PosX));
  EXPECT_EQ(scene_.faces()[2].rgba[0], 200) << "the second update left +Y as the first made it";
}

TEST_F(SceneStateChanges, EveryFaceARoomOrAnUploadIsWhole) {
  uint64_t g = scene_.environment_generation();
  ASSERT_TRUE(scene_.update_faces(scene_.faces(), FaceMask().set()).ok());
  EXPECT_TRUE(scene_.environment_changes_since(g).whole) << "six faces: a whole upload costs the same";

  g = scene_.environment_generation();
  ASSERT_FALSE(scene_.select(p::SelectScene{.room_half_size = 6.0f}, nullptr, p::Limits{}).has_value());
  EXPECT_TRUE(scene_.environment_changes_since(g).whole) << "a new room";

  g = scene_.environment_generation();
  ASSERT_TRUE(scene_.update_faces(painted(scene_, CubeFace::NegZ, 9), only(CubeFace::NegZ)).ok());
  const uint64_t before_upload = scene_.environment_generation();
  p::UploadEnvironment upload;
  for (const Image& f : scene_.faces())
    upload.images.push_back({.format = p::ImageFormat::RawRgba8, .width = kFace, .height = kFace, .data = f.rgba});
  gl::CubeFaces decoded;
  ASSERT_FALSE(decode_environment(upload, decoded).has_value());
  ASSERT_FALSE(scene_.set_environment(std::move(decoded)).has_value());
  EXPECT_TRUE(scene_.environment_changes_since(before_upload).whole) << "an upload replaces everything";
  EXPECT_TRUE(scene_.environment_changes_since(g).whole);
}

TEST_F(SceneStateChanges, RefusedUpdatesChangeNothing) {
  const uint64_t g = scene_.environment_generation();
  const gl::CubeFaces before = scene_.faces();
  gl::CubeFaces wrong = before;
  wrong[1] = Image(kFace * 2, kFace * 2);
  EXPECT_FALSE(scene_.update_faces(wrong, only(CubeFace::NegX)).ok());
  wrong[1] = Image(kFace, kFace - 1);
  EXPECT_FALSE(scene_.update_faces(wrong, only(CubeFace::NegX) | only(CubeFace::PosX)).ok());
  wrong[1] = Image(kFace, kFace);
  wrong[1].rgba.pop_back();
  EXPECT_FALSE(scene_.update_faces(wrong, only(CubeFace::NegX)).ok());
  EXPECT_TRUE(scene_.update_faces(wrong, FaceMask()).ok()) << "faces outside the mask are not read";
  EXPECT_EQ(scene_.environment_generation(), g);
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(scene_.faces()[i].rgba, before[i].rgba);
}

}  // namespace
}  // namespace envmap::server
