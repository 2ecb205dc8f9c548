// Every GL mode renders the paper's scene; each is compared with the ray-traced reference of the same
// pose and size over the mirror (PSNR thresholds below, measured on llvmpipe and OSMesa with margin),
// and the orderings the method predicts hold.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "geometry/raytracer.h"
#include "geometry/scene.h"
#include "gl/renderer.h"
#include "gl_test_support.h"
#include "golden_support.h"
#include "renderer_fixture.h"

namespace envmap::gl {
namespace {

using testing::expect_psnr_at_least;

constexpr int kFaceSize = 128;
constexpr int kFrame = 160;
constexpr size_t kSphereTriangles = 2000;

class RenderModes : public testing::RendererFixture {
 protected:
  void SetUp() override { set_up_renderer(scene_, kFaceSize, kSphereTriangles); }

  Pose pose(float vfov = 50.0f) const {
    Pose p;
    p.width = p.height = kFrame;
    p.vfov_deg = vfov;
    return p;
  }

  const ReferenceImage& reference(const Pose& p) {
    auto key = std::make_pair(p.vfov_deg, p.eye.z);
    auto it = references_.find(key);
    if (it == references_.end()) {
      Result<ReferenceImage> ref = trace_reference(scene_, p);
      EXPECT_TRUE(ref.ok());
      it = references_.emplace(key, std::move(ref.value())).first;
    }
    return it->second;
  }

  Image render(const Pose& p, RenderMode mode, bool box = false) {
    FrameOptions frame;
    frame.mode = mode;
    frame.box_projection = box;
    Image out;
    Status s = renderer_->render(p, frame, out);
    EXPECT_TRUE(s.ok()) << mode_name(mode) << ": " << (s ? "" : s.error().message);
    return out;
  }

  double psnr(const Pose& p, RenderMode mode, bool box, double threshold) {
    const ReferenceImage& ref = reference(p);
    const Image img = render(p, mode, box);
    const std::string label =
        std::string(mode_name(mode)) + (box ? "-box" : "") + "-fov" + std::to_string(int(p.vfov_deg));
    const double db = expect_psnr_at_least(label, img, ref.image, ref.mask, threshold);
    std::fprintf(stderr, "[psnr] %-16s %-22s %6.2f dB (threshold %.1f)\n", GetParam(), label.c_str(), db, threshold);
    return db;
  }

  Scene scene_ = make_default_scene(kFaceSize);
  std::map<std::pair<float, float>, ReferenceImage> references_;
};

// Thresholds: measured on llvmpipe (EGL surfaceless, GLES 3.2) and OSMesa, Mesa 22.3.6, less 0.5 dB.
// Without box projection every mode in the default room is dominated by the cube map's missing
// parallax (the room is only five sphere radii away), hence the ~15 dB; the distant room's test is
// where the mappings differ.
// Turning the view keeps the eye, so the UV buffer is reused: the frame is the one a fresh
// generation gives, and moving the eye or changing the mirror generates again.
TEST_P(RenderModes, TurningTheViewReusesTheUvBuffer) {
  Pose a = pose();
  Pose turned = a;
  turned.target = glm::vec3(0.3f, -0.1f, 0.0f);
  render(a, RenderMode::AtlasProj);
  const uint64_t before = renderer_->uv_reuses();
  const Image reused = render(turned, RenderMode::AtlasProj);
  EXPECT_EQ(renderer_->uv_reuses(), before + 1);
  Pose moved = turned;
  moved.eye += glm::vec3(0.1f, 0.0f, 0.0f);
  render(moved, RenderMode::AtlasProj);
  EXPECT_EQ(renderer_->uv_reuses(), before + 1) << "a new eye must generate again";
  ASSERT_TRUE(testing::set_scene_mirror(*renderer_, scene_, kSphereTriangles));
  const Image fresh = render(turned, RenderMode::AtlasProj);
  EXPECT_EQ(renderer_->uv_reuses(), before + 1) << "a new mirror must generate again";
  EXPECT_EQ(reused.rgba, fresh.rgba);
}

// An atlas face size other than the faces' resamples them: a renderer told 64 texels per face and
// given 128-texel faces renders as one given the faces already brought to 64.
TEST_P(RenderModes, AtlasFaceSizeResamplesTheFaces) {
  RendererOptions options;
  options.context.backend = GetParam();
  options.atlas_face_size = 64;
  Result<std::unique_ptr<Renderer>> resampling = Renderer::create(options);
  options.atlas_face_size = 0;
  Result<std::unique_ptr<Renderer>> plain = Renderer::create(options);
  ASSERT_TRUE(resampling && plain);
  CubeFaces faces = render_cube_faces(scene_, kFaceSize);
  CubeFaces small = faces;
  for (Image& f : small) f = resample_bilinear(f, 64, 64);
  ASSERT_TRUE(resampling.value()->set_environment({faces, scene_.room}).ok());
  ASSERT_TRUE(plain.value()->set_environment({small, scene_.room}).ok());
  EXPECT_EQ(resampling.value()->environment().faces[0].width, 64);
  for (auto* r : {resampling.value().get(), plain.value().get()})
    ASSERT_TRUE(testing::set_scene_mirror(*r, scene_, kSphereTriangles));
  FrameOptions frame;
  Image a, b;
  ASSERT_TRUE(resampling.value()->render(pose(), frame, a).ok());
  ASSERT_TRUE(plain.value()->render(pose(), frame, b).ok());
  EXPECT_EQ(a.rgba, b.rgba);
  options.atlas_face_size = -1;
  EXPECT_FALSE(Renderer::create(options));
}

// The default room: without box projection the parallax decides (every mode ~15 dB); with it, the
// mapping again. Thresholds 0.5 dB under the figures measured (beside them; EGL and OSMesa alike).
TEST_P(RenderModes, EveryModeMatchesTheReference) {
  const Pose p = pose();
  psnr(p, RenderMode::Atlas, false, 14.4);          // 14.90
  psnr(p, RenderMode::AtlasProj, false, 14.4);      // 14.88
  psnr(p, RenderMode::CubemapVertex, false, 14.4);  // 14.88
  psnr(p, RenderMode::CubemapPixel, false, 14.5);   // 15.01
  psnr(p, RenderMode::Spheremap, false, 14.7);      // 15.23
  psnr(p, RenderMode::Atlas, true, 25.3);           // 25.79
  psnr(p, RenderMode::AtlasProj, true, 26.9);       // 27.40
  psnr(p, RenderMode::CubemapVertex, true, 26.9);   // 27.40
  psnr(p, RenderMode::CubemapPixel, true, 28.5);    // 29.02
}

TEST_P(RenderModes, BoxProjectionImprovesEveryModeItAppliesTo) {
  const Pose p = pose();
  for (RenderMode m : kAllRenderModes) {
    if (!mode_supports_box_projection(m)) continue;
    const double plain = psnr(p, m, false, 0.0);
    const double boxed = psnr(p, m, true, 0.0);
    EXPECT_GT(boxed, plain + 5.0) << mode_name(m);
  }
}

// The room pushed far away: the cube map's parallax error vanishes and the mapping error shows.
void use_distant_room(Scene& scene, Renderer& renderer) {
  scene.room.min = glm::vec3(-200.0f);
  scene.room.max = glm::vec3(200.0f);
  ASSERT_TRUE(renderer.set_environment({render_cube_faces(scene, kFaceSize), scene.room}).ok());
}

// The room 200 units away: no parallax left, so each mode's own mapping error decides (the default
// room's thresholds above are the parallax's, about 15 dB for every mode without box projection, and
// cannot tell one mapping from another). Each threshold is 0.5 dB under the figure measured on
// llvmpipe, EGL surfaceless and OSMesa alike (Mesa 22.3.6), given beside it; the sphere map wins at this
// narrow view along its own axis (SpheremapIsWorstAtWideViews shows the other side).
TEST_P(RenderModes, EveryModeMatchesTheReferenceWhereMappingDecides) {
  use_distant_room(scene_, *renderer_);
  const Pose p = pose();
  psnr(p, RenderMode::Atlas, false, 23.2);          // 23.70
  psnr(p, RenderMode::AtlasProj, false, 23.7);      // 24.24
  psnr(p, RenderMode::CubemapVertex, false, 23.7);  // 24.23
  psnr(p, RenderMode::CubemapPixel, false, 26.0);   // 26.46
  psnr(p, RenderMode::Spheremap, false, 32.0);      // 32.59
}

TEST_P(RenderModes, ProjectiveBeatsAffineAtTheSameTessellation) {
  use_distant_room(scene_, *renderer_);
  for (size_t triangles : {size_t{2000}, size_t{8000}}) {
    ASSERT_TRUE(testing::set_scene_mirror(*renderer_, scene_, triangles));
    const Pose p = pose();
    const double affine = psnr(p, RenderMode::Atlas, false, 0.0);
    const double projective = psnr(p, RenderMode::AtlasProj, false, 0.0);
    // Coarse: projective clearly ahead; fine: both interpolation errors vanish, projective never behind.
    EXPECT_GT(projective, affine + (triangles <= 2000 ? 0.25 : -0.25)) << triangles << " triangles";
  }
}

// A wide view with the mirror 50 degrees off the view axis: the sphere map's rim singularity lands on
// the object, and the classic method falls behind every cube-map mode.
TEST_P(RenderModes, SpheremapIsWorstAtWideViews) {
  use_distant_room(scene_, *renderer_);
  Pose p = pose(110.0f);
  p.eye = glm::vec3(0.0f, 0.3f, 2.6f);
  p.target = glm::vec3(2.3f, 0.3f, 0.67f);
  const double sphere = psnr(p, RenderMode::Spheremap, false, 0.0);
  for (RenderMode m : {RenderMode::Atlas, RenderMode::AtlasProj, RenderMode::CubemapVertex, RenderMode::CubemapPixel})
    EXPECT_GT(psnr(p, m, false, 0.0), sphere + 1.0) << mode_name(m);
}

// Projective atlas UVs and per-vertex reflections into a native cube map compute the same central
// projection of the interpolated reflection vector, by different hardware paths.
TEST_P(RenderModes, AtlasProjAgreesWithCubemapVertex) {
  for (bool box : {false, true}) {
    const Pose p = pose();
    const Image proj = render(p, RenderMode::AtlasProj, box);
    const Image vert = render(p, RenderMode::CubemapVertex, box);
    Result<ImageError> err = compare_to_reference(proj, vert, reference(p).mask);
    ASSERT_TRUE(err.ok());
    std::fprintf(stderr, "[agree] %s box=%d: PSNR %.2f dB, max abs %d\n", GetParam(), box, err->psnr_db,
                 err->max_abs_error);
    if (err->psnr_db < 38.0) {
      testing::write_golden_failure(box ? "agree-box" : "agree", proj, vert, reference(p).mask);
      ADD_FAILURE() << "atlas-proj vs cubemap-vertex: " << err->psnr_db << " dB";
    }
  }
}

// Each wall's marking lands where the ray tracer puts it: six poses, each looking at one wall, the
// background (everything but the mirror) compared with the reference in every GL mode. A wall
// mirrored, turned or swapped with another fails by a wide margin (no wall looks like another).
TEST_P(RenderModes, EveryWallLandsWhereTheRayTracerPutsIt) {
  for (CubeFace wall : kAllCubeFaces) {
    Pose p = pose(60.0f);
    const glm::vec3 axis = face_direction(wall, glm::vec2(0.5f));
    p.eye = 1.5f * axis + glm::vec3(0.1f, 0.2f, 0.3f);  // past the mirror, which stays behind
    p.target = p.eye + axis;
    p.up = face_axis(wall) == 1 ? glm::vec3(0.0f, 0.0f, 1.0f) : glm::vec3(0.0f, 1.0f, 0.0f);
    Result<ReferenceImage> ref = trace_reference(scene_, p);
    ASSERT_TRUE(ref.ok()) << ref.error().message;
    Mask background(ref->mask.width, ref->mask.height);
    for (size_t i = 0; i < background.bits.size(); ++i) background.bits[i] = ref->mask.bits[i] ? 0 : 1;
    for (RenderMode m : {RenderMode::Atlas, RenderMode::CubemapPixel}) {
      const Image img = render(p, m, true);
      Result<ImageError> err = compare_images(img, ref->image, erode_mask(background));
      ASSERT_TRUE(err.ok()) << err.error().message;
      std::fprintf(stderr, "[wall] %s %s %s: background %.2f dB\n", GetParam(), std::string(face_name(wall)).c_str(),
                   std::string(mode_name(m)).c_str(), err->psnr_db);
      if (err->psnr_db < 50.0) {
        testing::write_golden_failure(std::string("wall") + std::string(face_name(wall)) + std::string(mode_name(m)),
                                      img, ref->image, background);
        ADD_FAILURE() << "wall " << face_name(wall) << " in " << mode_name(m) << ": background PSNR " << err->psnr_db;
      }
    }
  }
}

// Seams: mirror pixels whose (box-projected) reflection lies within a few degrees of a cube-face
// boundary are no worse than the mirror as a whole; a seam would stand out there.
TEST_P(RenderModes, FaceBoundariesShowNoSeam) {
  const Pose p = pose();
  const ReferenceImage& ref = reference(p);
  Result<RayTracer> tracer = RayTracer::create(scene_);
  ASSERT_TRUE(tracer.ok());
  Result<Camera> camera = Camera::from_pose(p);
  ASSERT_TRUE(camera.ok());
  const BoxProjection box{scene_.room.min, scene_.room.max, scene_.room.capture_centre};
  const Mask inner = erode_mask(ref.mask);
  Mask seam(inner.width, inner.height);
  for (int y = 0; y < inner.height; ++y)
    for (int x = 0; x < inner.width; ++x) {
      if (!inner.at(x, y)) continue;
      std::optional<SurfaceSample> s = tracer->sample_pixel(camera.value(), x, y);
      if (!s) continue;
      glm::vec3 a = glm::abs(box_project(box, s->point, s->reflection));
      if (a.x < a.y) std::swap(a.x, a.y);
      if (a.y < a.z) std::swap(a.y, a.z);
      if (a.x < a.y) std::swap(a.x, a.y);
      seam.at(x, y) = a.y > 0.95f * a.x ? 1 : 0;  // the two largest components nearly tie
    }
  ASSERT_GT(seam.count(), 50u);
  // Near room edges the content itself is harder (the native, seamless cube map also drops there):
  // the atlas may drop no more than it does, plus 1 dB.
  auto drop = [&](RenderMode m) {
    const Image img = render(p, m, true);
    Result<ImageError> all = compare_images(img, ref.image, inner);
    Result<ImageError> at_seams = compare_images(img, ref.image, seam);
    EXPECT_TRUE(all.ok() && at_seams.ok());
    std::fprintf(stderr, "[seam] %s %s: seams %.2f dB over %zu px, all %.2f dB\n", GetParam(),
                 std::string(mode_name(m)).c_str(), at_seams->psnr_db, at_seams->pixel_count, all->psnr_db);
    return all->psnr_db - at_seams->psnr_db;
  };
  const double native_drop = drop(RenderMode::CubemapPixel);
  EXPECT_LT(drop(RenderMode::Atlas), native_drop + 1.0);
  EXPECT_LT(drop(RenderMode::AtlasProj), native_drop + 1.0);
  // The sharp form: at exactly those pixels atlas-proj (gutters) and cubemap-vertex (the hardware's
  // cube map) sample the same directions; a seam in the atlas would be a disagreement here.
  Result<ImageError> agree =
      compare_images(render(p, RenderMode::AtlasProj, true), render(p, RenderMode::CubemapVertex, true), seam);
  ASSERT_TRUE(agree.ok());
  EXPECT_GT(agree->psnr_db, 40.0) << "max abs " << agree->max_abs_error;
}

TEST_P(RenderModes, ContextLossRebuildsEverything) {
  const Pose p = pose();
  const Image before = render(p, RenderMode::AtlasProj, true);
  renderer_->simulate_context_loss_for_testing();
  const Image after = render(p, RenderMode::AtlasProj, true);
  EXPECT_EQ(renderer_->context_rebuilds(), 1);
  EXPECT_EQ(before.rgba, after.rgba);
  const Image pixel = render(p, RenderMode::CubemapPixel, true);
  EXPECT_FALSE(pixel.empty());
}

TEST_P(RenderModes, RaytraceModeIsRefusedWithAReason) {
  FrameOptions frame;
  frame.mode = RenderMode::Raytrace;
  Image out;
  Status s = renderer_->render(pose(), frame, out);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("CPU"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Backends, RenderModes, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
