// How a request's quality resolves (server/render_quality.h): the daemon's preset for requests that
// name none, the request's own preset otherwise; the daemon's --max-direction-error over its own
// preset only; version 3 fields over any preset; box projection by the preset's rule only where the
// environment was captured in the room; a preset's supersampling lowered for frames too large for it.
// The preset values are written out here, so that a preset that changes fails this test.
#include <gtest/gtest.h>

#include "server/render_quality.h"

namespace envmap::server {
namespace {

namespace p = protocol;

constexpr SceneQualityFacts kRoom{.environment_in_room = true};
constexpr SceneQualityFacts kInfinity{.environment_in_room = false};

p::Render render(p::RenderMode mode = p::RenderMode::AtlasProj) {
  p::Render m;
  m.mode = mode;
  return m;
}

TEST(RenderQuality, ADaemonWithNoSettingsDrawsTheBalancedPreset) {
  const RenderServiceOptions daemon;
  const ResolvedQuality q = resolve_quality(render(), daemon, kRoom);
  EXPECT_EQ(q.samples_per_axis, 2);
  EXPECT_FLOAT_EQ(q.max_direction_error, 0.1f);
  EXPECT_TRUE(q.box_projection);
  EXPECT_FALSE(q.mipmapped) << "no mip chains without --mipmaps";
  EXPECT_EQ(q.reference_samples, 1);
  // At infinity (uploaded faces) no box projection unless asked.
  EXPECT_FALSE(resolve_quality(render(), daemon, kInfinity).box_projection);
  p::Render asked = render();
  asked.box_projection = true;
  EXPECT_TRUE(resolve_quality(asked, daemon, kInfinity).box_projection);
  // Refinement is the atlas modes' only; cubemap-pixel is supersampled and box-projected.
  const ResolvedQuality pixel = resolve_quality(render(p::RenderMode::CubemapPixel), daemon, kRoom);
  EXPECT_EQ(pixel.max_direction_error, 0.0f);
  EXPECT_EQ(pixel.samples_per_axis, 2);
  EXPECT_TRUE(pixel.box_projection);
  // Spheremap has no box projection; a trace is not supersampled by a preset.
  EXPECT_FALSE(resolve_quality(render(p::RenderMode::Spheremap), daemon, kRoom).box_projection);
  const ResolvedQuality trace = resolve_quality(render(p::RenderMode::Raytrace), daemon, kRoom);
  EXPECT_EQ(trace.samples_per_axis, 1);
  EXPECT_EQ(trace.reference_samples, 1);
  EXPECT_FALSE(trace.box_projection);
}

TEST(RenderQuality, TheFastAndReferencePresets) {
  RenderServiceOptions daemon;
  daemon.quality = gl::QualityPreset::Fast;
  const ResolvedQuality fast = resolve_quality(render(), daemon, kRoom);
  EXPECT_EQ(fast.samples_per_axis, 1);
  EXPECT_EQ(fast.max_direction_error, 0.0f);
  EXPECT_FALSE(fast.box_projection);
  daemon.quality = gl::QualityPreset::Reference;
  daemon.mipmaps = true;
  const ResolvedQuality reference = resolve_quality(render(), daemon, kRoom);
  EXPECT_EQ(reference.samples_per_axis, 4);
  EXPECT_FLOAT_EQ(reference.max_direction_error, 0.05f);
  EXPECT_TRUE(reference.box_projection);
  EXPECT_TRUE(reference.mipmapped);
}

TEST(RenderQuality, ARequestsPresetAndFieldsOverrideTheDaemons) {
  RenderServiceOptions daemon;
  daemon.max_direction_error = 0.0f;  // --max-direction-error 0: the daemon's preset without refinement
  EXPECT_EQ(resolve_quality(render(), daemon, kRoom).max_direction_error, 0.0f);
  p::Render named = render();
  named.quality = p::RenderQuality{};
  named.preset_quality = p::RenderPresetQuality{.preset = p::QualityPreset::Reference};
  EXPECT_FLOAT_EQ(resolve_quality(named, daemon, kRoom).max_direction_error, 0.05f)
      << "a preset the request names is that preset";
  named.quality->flags = p::kQualityDirectionErrorSet;
  named.quality->max_direction_error = 0.5f;
  named.preset_quality->samples_per_axis = 3;
  named.preset_quality->projection = p::Projection::Infinite;
  const ResolvedQuality q = resolve_quality(named, daemon, kRoom);
  EXPECT_FLOAT_EQ(q.max_direction_error, 0.5f);
  EXPECT_EQ(q.samples_per_axis, 3);
  EXPECT_FALSE(q.box_projection);
  named.preset_quality->projection = p::Projection::Box;
  EXPECT_TRUE(resolve_quality(named, daemon, kInfinity).box_projection);
}

TEST(RenderQuality, GetUvsFollowsThePresetsBoundAndProjection) {
  const RenderServiceOptions daemon;
  p::GetUvs g;
  ResolvedUvQuality q = resolve_uv_quality(g, daemon, kRoom);
  EXPECT_FLOAT_EQ(q.max_direction_error, 0.1f);
  EXPECT_TRUE(q.box_projection);
  EXPECT_FALSE(resolve_uv_quality(g, daemon, kInfinity).box_projection);
  g.quality = p::UvQuality{};
  g.preset_quality = p::UvPresetQuality{.preset = p::QualityPreset::Fast};
  q = resolve_uv_quality(g, daemon, kRoom);
  EXPECT_EQ(q.max_direction_error, 0.0f);
  EXPECT_FALSE(q.box_projection);
  EXPECT_EQ(uv_quality_refusal(g, false), std::nullopt);
  g.preset_quality->projection = p::Projection::Box;
  EXPECT_NE(uv_quality_refusal(g, false), std::nullopt) << "box projection without a room";
}

TEST(RenderQuality, RefusesWhatTheModeOrSceneCannotDraw) {
  const RenderServiceOptions daemon;
  p::Render trace = render(p::RenderMode::Raytrace);
  trace.quality = p::RenderQuality{};
  trace.preset_quality = p::RenderPresetQuality{.samples_per_axis = 2};
  EXPECT_NE(quality_refusal(trace, gl::RenderMode::Raytrace, daemon, true), std::nullopt);
  p::Render box = render(p::RenderMode::Spheremap);
  box.quality = p::RenderQuality{};
  box.preset_quality = p::RenderPresetQuality{.projection = p::Projection::Box};
  EXPECT_NE(quality_refusal(box, gl::RenderMode::Spheremap, daemon, true), std::nullopt);
  box.mode = p::RenderMode::AtlasProj;
  EXPECT_EQ(quality_refusal(box, gl::RenderMode::AtlasProj, daemon, true), std::nullopt);
  EXPECT_NE(quality_refusal(box, gl::RenderMode::AtlasProj, daemon, false), std::nullopt);
}

TEST(RenderQuality, APresetsSupersamplingGivesWayForLargeFrames) {
  EXPECT_EQ(supersampled_target_bytes(1920, 1080, 1), 0u);
  EXPECT_EQ(supersampled_target_bytes(1920, 1080, 2), uint64_t{8} * 3840 * 2160);
  EXPECT_EQ(preset_samples_that_fit(1920, 1080, 2), 2) << "1080p at 2x2: 66 MB";
  EXPECT_EQ(preset_samples_that_fit(1920, 1080, 4), 2) << "1080p at 4x4: 265 MB, past the cap";
  EXPECT_EQ(preset_samples_that_fit(3840, 2160, 2), 1);
  EXPECT_EQ(preset_samples_that_fit(512, 512, 4), 4);
  EXPECT_EQ(preset_samples_that_fit(2048, 2048, 2), 1) << "2048² at 2x2: 128 MiB";
  EXPECT_EQ(preset_samples_that_fit(4096, 16, 4), 2) << "the width at 4x would pass the GL size";
}

}  // namespace
}  // namespace envmap::server
