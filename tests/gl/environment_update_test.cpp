// Renderer::update_environment_faces against set_environment: one renderer only ever refreshes the
// changed faces, a second takes every new environment whole, and their frames (every GL mode, eyes
// that see every face in the mirror and the walls) are equal bit for bit after each step, with and
// without mipmaps (then mipmapped frames, which read GLES 3's exact chain and GLES 2's chain down to
// 1x1), with faces resampled to the atlas face size, after a context loss, and when a new face size
// makes the refresh a whole upload.
// The counters show what each step uploaded.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "geometry/scene.h"
#include "gl/renderer.h"
#include "gl_test_support.h"
#include "noise_faces.h"

namespace envmap::gl {
namespace {

constexpr int kFrame = 64;
constexpr size_t kSphereTriangles = 600;

// Drawn faces: opaque noise.
CubeFaces noise_faces(int n, unsigned seed) { return testing::noise_faces(n, seed, /*opaque=*/true); }

// Eyes around the sphere, inside the room: between them the mirror and the background sample every
// face and every face edge.
std::vector<Pose> poses() {
  std::vector<Pose> out;
  for (glm::vec3 eye : {glm::vec3(0.6f, 1.2f, 3.2f), glm::vec3(-3.1f, -0.8f, 0.4f), glm::vec3(0.4f, -2.9f, -1.5f),
                        glm::vec3(2.5f, 2.0f, -2.5f)}) {
    Pose p;
    p.eye = eye;
    p.width = p.height = kFrame;
    out.push_back(p);
  }
  return out;
}

struct Config {
  std::string name;
  bool mipmaps = false;
  bool gles2 = false;
  int atlas_face_size = 0;
  int gutter = 4;  // with 32-texel faces: exact mip levels 0..2
};

class EnvironmentUpdate : public ::testing::TestWithParam<const char*> {
 protected:
  std::unique_ptr<Renderer> make(const Config& c, std::string& why) {
    RendererOptions options;
    options.context.backend = GetParam();
    options.context.allow_gles3 = !c.gles2;
    options.mipmaps = c.mipmaps;
    options.atlas_face_size = c.atlas_face_size;
    options.atlas_gutter = c.gutter;
    Result<std::unique_ptr<Renderer>> r = Renderer::create(options);
    if (!r) {
      why = r.error().message;
      return nullptr;
    }
    return std::move(r.value());
  }

  // Every GL mode from every pose, concatenated; mipmapped (trilinear, reading every level) when the
  // renderer has the chains.
  static std::vector<uint8_t> frames(Renderer& r, bool mipmapped) {
    std::vector<uint8_t> all;
    for (const Pose& p : poses())
      for (RenderMode mode : {RenderMode::Atlas, RenderMode::AtlasProj, RenderMode::CubemapVertex,
                              RenderMode::CubemapPixel, RenderMode::Spheremap}) {
        FrameOptions frame;
        frame.mode = mode;
        frame.mipmapped = mipmapped;
        frame.sphere_map_size = 64;
        Image out;
        Status s = r.render(p, frame, out);
        EXPECT_TRUE(s.ok()) << (s ? "" : s.error().message);
        all.insert(all.end(), out.rgba.begin(), out.rgba.end());
      }
    return all;
  }

  void run(const Config& c) {
    SCOPED_TRACE(c.name);
    std::string why;
    std::unique_ptr<Renderer> partial = make(c, why), whole = make(c, why);
    if (!partial || !whole) GTEST_SKIP() << "no GL renderer on " << GetParam() << ": " << why;
    const Scene scene = make_default_scene(32);
    CubeFaces faces = render_cube_faces(scene, 32);
    const Status first = partial->set_environment({faces, scene.room});
    if (!first && c.mipmaps) GTEST_SKIP() << c.name << ": " << first.error().message;
    ASSERT_TRUE(first.ok()) << first.error().message;
    ASSERT_TRUE(whole->set_environment({faces, scene.room}).ok());
    Result<MirrorGeometry> mirror = mirror_geometry(scene.mirror, kSphereTriangles);
    ASSERT_TRUE(mirror.ok());
    ASSERT_TRUE(partial->set_mirror(mirror->mesh, mirror->transform).ok());
    ASSERT_TRUE(whole->set_mirror(mirror->mesh, mirror->transform).ok());

    uint64_t face_uploads = 6;
    unsigned seed = 10;
    auto step = [&](FaceMask changed, const char* what) {
      const CubeFaces fresh = noise_faces(32, ++seed);
      for (size_t i = 0; i < 6; ++i)
        if (changed.test(i)) faces[i] = fresh[i];
      ASSERT_TRUE(partial->update_environment_faces(faces, changed).ok()) << what;
      ASSERT_TRUE(whole->set_environment({faces, scene.room}).ok()) << what;
      face_uploads += changed.count();
      EXPECT_EQ(partial->environment_face_uploads(), face_uploads) << what;
      EXPECT_EQ(frames(*partial, c.mipmaps), frames(*whole, c.mipmaps))
          << what << ": frames after a face refresh differ from a whole upload's";
    };
    step(FaceMask().set(face_index(CubeFace::PosY)), "+Y");
    step(FaceMask().set(face_index(CubeFace::PosX)).set(face_index(CubeFace::NegZ)), "+X -Z (neighbours)");
    step(FaceMask().set(face_index(CubeFace::NegX)).set(face_index(CubeFace::NegY)).set(face_index(CubeFace::PosZ)),
         "-X -Y +Z");
    step(FaceMask().set(), "all six");
    EXPECT_EQ(partial->environment_full_uploads(), 1u) << "the refreshes were all partial";

    // The rebuild after a loss starts from the CPU copies, which the refreshes kept up to date.
    partial->simulate_context_loss_for_testing();
    EXPECT_EQ(frames(*partial, c.mipmaps), frames(*whole, c.mipmaps)) << "after the context rebuild";
    EXPECT_EQ(partial->context_rebuilds(), 1);
    face_uploads += 6;  // the rebuild's whole upload
    step(FaceMask().set(face_index(CubeFace::NegZ)), "-Z after the rebuild");
  }
};

TEST_P(EnvironmentUpdate, EqualsAWholeUpload) { run({.name = "plain"}); }
TEST_P(EnvironmentUpdate, EqualsAWholeUploadWithMipmaps) { run({.name = "mipmaps", .mipmaps = true}); }
TEST_P(EnvironmentUpdate, EqualsAWholeUploadWithGles2Mipmaps) {
  run({.name = "gles2 mipmaps", .mipmaps = true, .gles2 = true});
}
TEST_P(EnvironmentUpdate, EqualsAWholeUploadWithResampledFaces) {
  run({.name = "resampled", .atlas_face_size = 24, .gutter = 2});
}

TEST_P(EnvironmentUpdate, ANewFaceSizeIsAWholeUpload) {
  std::string why;
  std::unique_ptr<Renderer> r = make({.name = "size"}, why);
  if (!r) GTEST_SKIP() << "no GL renderer on " << GetParam() << ": " << why;
  const Scene scene = make_default_scene(32);
  EXPECT_FALSE(r->update_environment_faces(render_cube_faces(scene, 32), FaceMask().set()).ok())
      << "needs an environment first";
  ASSERT_TRUE(r->set_environment({render_cube_faces(scene, 32), scene.room}).ok());
  ASSERT_TRUE(r->update_environment_faces(noise_faces(16, 3), FaceMask().set(0)).ok());
  EXPECT_EQ(r->environment_full_uploads(), 2u);
  EXPECT_EQ(r->environment().faces[1].width, 16) << "every face came with the new size";

  CubeFaces bad = noise_faces(16, 4);
  bad[5] = Image(16, 8);
  EXPECT_FALSE(r->update_environment_faces(bad, FaceMask().set(5)).ok());
  EXPECT_FALSE(r->update_environment_faces(bad, FaceMask()).ok()) << "the faces are checked whatever the mask";
  EXPECT_EQ(r->environment_face_uploads(), 12u) << "refused updates upload nothing";
}

INSTANTIATE_TEST_SUITE_P(Backends, EnvironmentUpdate, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
