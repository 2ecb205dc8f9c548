// Mipmapped frames: a renderer created with mipmaps builds seamless mip chains (the atlas's gutter
// widened to mipmapped_gutter) and samples each frame trilinear or bilinear as FrameOptions::mipmapped
// asks. Mipmapped atlas-proj agrees with mipmapped cubemap-vertex (the hardware's cube-map chain) at
// the default gutter, on GLES 3 (the exact chain, GL_TEXTURE_MAX_LEVEL) and GLES 2 (the chain
// completed to 1x1); a bilinear frame from such a renderer is the frame of a renderer without mips
// and the same layout (atlas_layout_for: the gutter is the mipmapped one for both), bit for bit; a
// mipmapped frame from a renderer without mips is refused as the request's fault.
#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>
#include <string>

#include "geometry/image_metrics.h"
#include "geometry/raytracer.h"
#include "geometry/scene.h"
#include "gl/atlas_image.h"
#include "gl/renderer.h"
#include "gl_test_support.h"
#include "golden_support.h"

namespace envmap::gl {
namespace {

// envmap-render's defaults, the setting of docs/accuracy.md's mip-chain figures.
constexpr int kFaceSize = 256;
constexpr size_t kSphereTriangles = 4000;

struct Backend {
  const char* name;
  bool gles3;
};
const Backend kBackends[] = {{"egl-surfaceless", true}, {"egl-surfaceless", false}, {"osmesa", true}};

std::string backend_name(const ::testing::TestParamInfo<Backend>& p) {
  std::string name = std::string(p.param.name) + (p.param.gles3 ? "" : "_gles2");
  for (char& c : name)
    if (c == '-') c = '_';
  return name;
}

class MipmappedFrames : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    Result<MirrorGeometry> m = mirror_geometry(scene_.mirror, kSphereTriangles);
    ASSERT_TRUE(m.ok());
    mirror_ = std::move(m.value());
  }

  RendererOptions options(bool mipmaps) const {
    RendererOptions o;
    o.context.backend = GetParam().name;
    o.context.allow_gles3 = GetParam().gles3;
    o.mipmaps = mipmaps;
    return o;
  }

  std::unique_ptr<Renderer> make(const RendererOptions& o, std::string& why) {
    Result<std::unique_ptr<Renderer>> r = Renderer::create(o);
    if (!r) {
      why = r.error().message;
      return nullptr;
    }
    if (Status s = r.value()->set_environment({faces_, scene_.room}); !s) {
      why = s.error().message;  // no NPOT mipmaps on this GL
      return nullptr;
    }
    EXPECT_TRUE(r.value()->set_mirror(mirror_.mesh, mirror_.transform).ok());
    return std::move(r.value());
  }

  static Image render(Renderer& r, RenderMode mode, bool box, bool mipmapped, const Pose& pose = {}) {
    FrameOptions frame;
    frame.mode = mode;
    frame.box_projection = box;
    frame.mipmapped = mipmapped;
    frame.sphere_map_size = 128;
    Image out;
    Status s = r.render(pose, frame, out);
    EXPECT_TRUE(s.ok()) << mode_name(mode) << ": " << (s ? "" : s.error().message);
    return out;
  }

  const Mask& mirror_mask() {
    if (mask_.bits.empty()) {
      Result<ReferenceImage> ref = trace_reference(scene_, Pose{});
      EXPECT_TRUE(ref.ok());
      if (ref) mask_ = std::move(ref->mask);
    }
    return mask_;
  }

  Scene scene_ = make_default_scene(kFaceSize);
  CubeFaces faces_ = render_cube_faces(scene_, kFaceSize);
  MirrorGeometry mirror_;
  Mask mask_;
};

// Over the mirror at 512², the default pose and gutter, each case held to about 1 dB under what
// llvmpipe gives (Mesa 22.3.6; EGL surfaceless and OSMesa alike on GLES 3, OSMesa has no GLES 2 case):
// 53.42 dB plain and 55.23 box on GLES 3, 51.97 and 53.19 on GLES 2. The mipmapped gutter's chain must
// reach faces of 16 texels, which the default gutter 2 alone does not (docs/accuracy.md, "How deep the
// mip chain goes").
TEST_P(MipmappedFrames, AtlasProjAgreesWithCubemapVertexAtTheDefaultGutter) {
  const RendererOptions o = options(true);
  const AtlasLayout layout = atlas_layout_for(o, kFaceSize);
  EXPECT_EQ(layout.gutter, 16);
  EXPECT_EQ(exact_atlas_levels(layout), 5) << "faces of 256 down to 16";
  std::string why;
  std::unique_ptr<Renderer> r = make(o, why);
  if (!r) GTEST_SKIP() << GetParam().name << ": " << why;
  for (bool box : {false, true}) {
    const Image proj = render(*r, RenderMode::AtlasProj, box, true);
    const Image vert = render(*r, RenderMode::CubemapVertex, box, true);
    Result<ImageError> err = compare_to_reference(proj, vert, mirror_mask());
    ASSERT_TRUE(err.ok()) << err.error().message;
    const double min_db = GetParam().gles3 ? (box ? 54.5 : 52.5) : (box ? 52.5 : 51.0);
    std::fprintf(stderr, "[mip-agree] %s gles3=%d box=%d: PSNR %.2f dB (threshold %.1f), max abs %d\n", GetParam().name,
                 GetParam().gles3, box, err->psnr_db, min_db, err->max_abs_error);
    if (err->psnr_db < min_db) {
      testing::write_golden_failure(box ? "mip-agree-box" : "mip-agree", proj, vert, mirror_mask());
      ADD_FAILURE() << "mipmapped atlas-proj vs mipmapped cubemap-vertex: " << err->psnr_db << " dB";
    }
  }
}

// Every GL mode, bilinear: the renderer with mips draws what one without them draws from the same
// layout, also after a mipmapped frame switched the filter and back; a mipmapped frame differs.
TEST_P(MipmappedFrames, ABilinearFrameIsTheFrameOfARendererWithoutMips) {
  const RendererOptions with = options(true);
  RendererOptions without = options(false);
  without.atlas_gutter = atlas_layout_for(with, kFaceSize).gutter;
  ASSERT_EQ(atlas_layout_for(without, kFaceSize), atlas_layout_for(with, kFaceSize));
  std::string why;
  std::unique_ptr<Renderer> mipped = make(with, why);
  if (!mipped) GTEST_SKIP() << GetParam().name << ": " << why;
  std::unique_ptr<Renderer> plain = make(without, why);
  ASSERT_TRUE(plain) << why;
  Pose pose;
  pose.width = pose.height = 128;
  for (RenderMode mode : {RenderMode::Atlas, RenderMode::AtlasProj, RenderMode::CubemapVertex, RenderMode::CubemapPixel,
                          RenderMode::Spheremap}) {
    SCOPED_TRACE(std::string(mode_name(mode)));
    const Image expected = render(*plain, mode, false, false, pose);
    EXPECT_EQ(render(*mipped, mode, false, false, pose).rgba, expected.rgba) << "bilinear before any mipmapped frame";
    const Image trilinear = render(*mipped, mode, false, true, pose);
    EXPECT_NE(trilinear.rgba, expected.rgba) << "the mipmapped frame reads the chains";
    EXPECT_EQ(render(*mipped, mode, false, true, pose).rgba, trilinear.rgba) << "trilinear again";
    EXPECT_EQ(render(*mipped, mode, false, false, pose).rgba, expected.rgba) << "bilinear after a mipmapped frame";
  }
}

TEST_P(MipmappedFrames, AMipmappedFrameNeedsARendererWithMips) {
  std::string why;
  std::unique_ptr<Renderer> r = make(options(false), why);
  if (!r) GTEST_SKIP() << GetParam().name << ": " << why;
  FrameOptions frame;
  frame.mipmapped = true;
  Image out;
  Status s = r->render(Pose{}, frame, out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::InvalidInput);
  EXPECT_NE(s.error().message.find("mipmaps"), std::string::npos) << s.error().message;
  EXPECT_TRUE(r->render(Pose{}, FrameOptions{}, out).ok()) << "the renderer still draws bilinear frames";
}

// A context rebuild starts bilinear again and the next frame's filter is set anew.
TEST_P(MipmappedFrames, TheFilterSurvivesAContextRebuild) {
  std::string why;
  std::unique_ptr<Renderer> r = make(options(true), why);
  if (!r) GTEST_SKIP() << GetParam().name << ": " << why;
  Pose pose;
  pose.width = pose.height = 96;
  const Image trilinear = render(*r, RenderMode::AtlasProj, true, true, pose);
  r->simulate_context_loss_for_testing();
  EXPECT_EQ(render(*r, RenderMode::AtlasProj, true, true, pose).rgba, trilinear.rgba);
  EXPECT_EQ(r->context_rebuilds(), 1);
}

INSTANTIATE_TEST_SUITE_P(Backends, MipmappedFrames, ::testing::ValuesIn(kBackends), backend_name);

}  // namespace
}  // namespace envmap::gl
