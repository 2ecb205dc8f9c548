// Version 3's quality end to end (SPEC.md §5.6, §5.8): refinement asked per request or left to the
// daemon's --max-direction-error, what each mode refuses, the bound on supersampled traces, and
// version 2 requests getting the daemon's settings. Against the envmapd binary on llvmpipe.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "daemon_fixture.h"

namespace envmap::server {
namespace {

using testing::Received;
using testing::TestClient;
namespace p = protocol;

// The built-in sphere at 800 triangles, refined by default to half a texel of a 64-texel face.
const std::vector<std::string> kArgs = {"--backend", "egl-surfaceless",       "--face-size", "64", "--sphere-triangles",
                                        "800",       "--max-direction-error", "0.5"};

template <class T>
std::optional<T> reply_as(const std::optional<Received>& r) {
  if (!r || !r->reply) return std::nullopt;
  if (const T* v = std::get_if<T>(&*r->reply)) return *v;
  return std::nullopt;
}

p::GetUvs uvs_request(std::optional<float> bound) {
  p::GetUvs g{.eye = {0.6f, 1.2f, 3.2f}, .face_size = 64};
  if (bound) g.quality = p::UvQuality{.flags = p::kQualityDirectionErrorSet, .max_direction_error = *bound};
  return g;
}

p::Render small_render(p::RenderMode mode, std::optional<p::RenderQuality> quality) {
  return p::Render{.eye = {0.6f, 1.2f, 3.2f}, .width = 48, .height = 48, .mode = mode, .quality = quality};
}

class Quality : public testing::DaemonTest {
 protected:
  Quality() : DaemonTest(kArgs, "quality-test") {}

  std::optional<p::UvBufferReply> uvs(TestClient& c, const p::GetUvs& request, uint64_t id) {
    EXPECT_TRUE(c.send(request, id));
    return c.expect<p::UvBufferReply>(id);
  }
  std::optional<p::ErrorReply> refusal(TestClient& c, const p::Render& request, uint64_t id) {
    EXPECT_TRUE(c.send(request, id));
    return reply_as<p::ErrorReply>(c.receive());
  }
};

TEST_F(Quality, RefinementIsTheRequestsOrTheDaemons) {
  TestClient v3 = client(3);
  const std::optional<p::UvBufferReply> off = uvs(v3, uvs_request(0.0f), 2);
  const std::optional<p::UvBufferReply> daemons = uvs(v3, uvs_request(std::nullopt), 3);
  const std::optional<p::UvBufferReply> fine = uvs(v3, uvs_request(0.1f), 4);
  ASSERT_TRUE(off && daemons && fine);
  // Each finer bound splits more; the daemon's 0.5 lies between off and 0.1.
  EXPECT_LT(off->vertices.size(), daemons->vertices.size());
  EXPECT_LT(daemons->vertices.size(), fine->vertices.size());
  // A version 2 request cannot say: it gets the daemon's setting, the same buffer.
  TestClient v2 = client(2);
  const std::optional<p::UvBufferReply> old = uvs(v2, uvs_request(std::nullopt), 2);
  ASSERT_TRUE(old);
  EXPECT_EQ(old->vertices, daemons->vertices);
  EXPECT_EQ(old->indices, daemons->indices);
  // Refined vertices lie on the smooth surface through the mesh, not on its flat triangles: the
  // buffer's points stray less from the unit sphere the mesh tessellates (the unrefined buffer's
  // clip points lie on chords, up to the sagitta inside it).
  const auto stray = [](const p::UvBufferReply& b) {
    float worst = 0.0f;
    for (const p::UvVertex& v : b.vertices)
      worst = std::max(worst, std::abs(1.0f - std::sqrt(v.position.x * v.position.x + v.position.y * v.position.y +
                                                        v.position.z * v.position.z)));
    return worst;
  };
  EXPECT_LT(stray(*fine), 0.5f * stray(*off));
  // And a frame asks the same way.
  ASSERT_TRUE(v3.send(small_render(p::RenderMode::AtlasProj, p::RenderQuality{.flags = p::kQualityDirectionErrorSet,
                                                                              .max_direction_error = 0.25f}),
                      5));
  EXPECT_TRUE(v3.expect<p::RenderedFrame>(5));
}

TEST_F(Quality, EachModeRefusesWhatItCannotDraw) {
  TestClient c = client(3);
  const struct Case {
    p::Render request;
    const char* says;
  } cases[] = {
      {small_render(p::RenderMode::CubemapPixel,
                    p::RenderQuality{.flags = p::kQualityDirectionErrorSet, .max_direction_error = 0.5f}),
       "max_direction_error refines the UV buffer of atlas and atlas-proj"},
      {small_render(p::RenderMode::AtlasProj, p::RenderQuality{.texture_filter = p::TextureFilter::Trilinear}),
       "this daemon runs without --mipmaps"},
      {small_render(p::RenderMode::Spheremap, p::RenderQuality{.texture_filter = p::TextureFilter::Trilinear}),
       "samples no environment texture"},
      {small_render(p::RenderMode::AtlasProj, p::RenderQuality{.reference_samples = 4}), "supersamples the ray tracer"},
  };
  uint64_t id = 10;
  for (const Case& k : cases) {
    SCOPED_TRACE(k.says);
    const std::optional<p::ErrorReply> e = refusal(c, k.request, ++id);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code, p::ErrorCode::UnsupportedMode);
    EXPECT_NE(e->message.find(k.says), std::string::npos) << e->message;
  }
  // Off is always allowed, whatever the mode: a client may send one quality with every request.
  ASSERT_TRUE(
      c.send(small_render(p::RenderMode::CubemapPixel, p::RenderQuality{.flags = p::kQualityDirectionErrorSet}), 30));
  EXPECT_TRUE(c.expect<p::RenderedFrame>(30));
}

TEST_F(Quality, SupersampledTracesAreBoundedBeforeAnyWork) {
  TestClient c = client(3);
  p::Render big = small_render(p::RenderMode::Raytrace, p::RenderQuality{.reference_samples = 8});
  big.width = 1024;
  big.height = 1024;  // 2^20 pixels at 64 rays each: 2^26 rays, twice the bound
  big.format = p::ImageFormat::Png;
  const std::optional<p::ErrorReply> e = refusal(c, big, 2);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::LimitExceeded);
  EXPECT_NE(e->message.find("67108864 rays"), std::string::npos) << e->message;
  // The same frame at one ray per pixel is version 2's trace, unbounded by this rule.
  ASSERT_TRUE(c.send(small_render(p::RenderMode::Raytrace, p::RenderQuality{.reference_samples = 1}), 3));
  EXPECT_TRUE(c.expect<p::RenderedFrame>(3));
}

TEST_F(Quality, ASupersampledTraceBlendsTheSilhouette) {
  TestClient c = client(3);
  const auto trace = [&c](uint32_t samples, uint64_t id) {
    EXPECT_TRUE(c.send(small_render(p::RenderMode::Raytrace, p::RenderQuality{.reference_samples = samples}), id));
    std::optional<p::RenderedFrame> f = c.expect<p::RenderedFrame>(id);
    return f ? f->inline_data : std::vector<uint8_t>{};
  };
  const std::vector<uint8_t> one = trace(0, 2), also_one = trace(1, 3), four = trace(4, 4);
  ASSERT_FALSE(one.empty());
  EXPECT_EQ(one, also_one) << "0 and 1 are both one ray per pixel";
  ASSERT_EQ(one.size(), four.size());
  size_t changed = 0;
  for (size_t i = 0; i < one.size(); ++i) changed += one[i] != four[i] ? 1 : 0;
  EXPECT_GT(changed, 0u) << "4x4 rays average edges that one ray does not";
}

// A daemon started with --mipmaps: the wider gutter its chain needs, trilinear by default, bilinear
// on request (and then the frame differs).
class QualityMipmapped : public testing::DaemonTest {
 protected:
  QualityMipmapped()
      : DaemonTest({"--backend", "egl-surfaceless", "--face-size", "64", "--sphere-triangles", "800", "--mipmaps"},
                   "mip-test") {}
};

TEST_F(QualityMipmapped, SamplesTheChainUnlessARenderAsksForBilinear) {
  TestClient c = client(3);
  ASSERT_TRUE(c.send(p::GetAtlas{}, 2));
  std::optional<p::AtlasReply> atlas = c.expect<p::AtlasReply>(2);
  ASSERT_TRUE(atlas);
  EXPECT_EQ(atlas->gutter, 4u) << "faces of 64 down to 16 texels take a gutter of 4";
  const auto frame = [&c](std::optional<p::RenderQuality> q, uint64_t id) {
    p::Render r = small_render(p::RenderMode::AtlasProj, q);
    r.width = r.height = 256;
    r.eye = {0.0f, 0.3f, 2.2f};  // close enough that the rim minifies
    EXPECT_TRUE(c.send(r, id));
    std::optional<p::RenderedFrame> f = c.expect<p::RenderedFrame>(id);
    return f ? f->inline_data : std::vector<uint8_t>{};
  };
  const std::vector<uint8_t> daemons = frame(std::nullopt, 3);
  const std::vector<uint8_t> trilinear = frame(p::RenderQuality{.texture_filter = p::TextureFilter::Trilinear}, 4);
  const std::vector<uint8_t> bilinear = frame(p::RenderQuality{.texture_filter = p::TextureFilter::Bilinear}, 5);
  ASSERT_FALSE(daemons.empty());
  EXPECT_EQ(daemons, trilinear);
  EXPECT_NE(daemons, bilinear);
  // A version 2 connection gets the daemon's setting too.
  TestClient v2 = client(2);
  p::Render r = small_render(p::RenderMode::AtlasProj, std::nullopt);
  r.width = r.height = 256;
  r.eye = {0.0f, 0.3f, 2.2f};
  ASSERT_TRUE(v2.send(r, 2));
  std::optional<p::RenderedFrame> f = v2.expect<p::RenderedFrame>(2);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->inline_data, trilinear);
}

TEST_F(Quality, AVersionTwoConnectionCannotSendTheVersionThreeLayout) {
  TestClient c = client(2);
  // The test client sends what it is given: a version 3 body on a version 2 connection is 16 bytes
  // too long.
  ASSERT_TRUE(c.send_raw(p::encode(small_render(p::RenderMode::AtlasProj, p::RenderQuality{}), 2)));
  const std::optional<p::ErrorReply> e = reply_as<p::ErrorReply>(c.receive());
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::TrailingBytes);
  ASSERT_TRUE(c.send(small_render(p::RenderMode::AtlasProj, std::nullopt), 3));
  EXPECT_TRUE(c.expect<p::RenderedFrame>(3));
}

}  // namespace
}  // namespace envmap::server
