#include "server/render_quality.h"

#include <algorithm>

#include "server/wire_convert.h"

namespace envmap::server {

namespace {

bool sets_direction_error(uint32_t flags) { return (flags & protocol::kQualityDirectionErrorSet) != 0; }

std::optional<gl::QualityPreset> wire_preset(protocol::QualityPreset preset) {
  switch (preset) {
    case protocol::QualityPreset::Default: return std::nullopt;
    case protocol::QualityPreset::Fast: return gl::QualityPreset::Fast;
    case protocol::QualityPreset::Balanced: return gl::QualityPreset::Balanced;
    case protocol::QualityPreset::Reference: return gl::QualityPreset::Reference;
  }
  return std::nullopt;
}

// The refinement bound of a preset: the daemon's own --max-direction-error overrides its preset's,
// not a preset the request names.
float preset_direction_error(gl::QualityPreset preset, bool request_named_it, const RenderServiceOptions& daemon) {
  if (!request_named_it && daemon.max_direction_error) return *daemon.max_direction_error;
  return gl::quality_knobs(preset).max_direction_error;
}

// Box projection: asked for (box_projection, or version 4's projection box), refused (projection
// infinite), or the preset's rule for the scene. A mode without box projection never gets it by
// the rule (quality_refusal refuses asking for it).
bool resolve_box(bool box_projection, protocol::Projection projection, const gl::QualityKnobs& knobs,
                 const SceneQualityFacts& scene, bool mode_takes_box) {
  if (box_projection || projection == protocol::Projection::Box) return true;
  if (projection == protocol::Projection::Infinite) return false;
  return knobs.box_projection_in_rooms && scene.environment_in_room && mode_takes_box;
}

// The preset a version 4 render or get_uvs names itself, or nothing (default, or an older request).
template <class Request>
std::optional<gl::QualityPreset> named_preset(const Request& request) {
  return request.preset_quality ? wire_preset(request.preset_quality->preset) : std::nullopt;
}

}  // namespace

gl::QualityPreset request_preset(const protocol::Render& request, const RenderServiceOptions& daemon) {
  return named_preset(request).value_or(daemon.quality);
}

gl::QualityPreset request_preset(const protocol::GetUvs& request, const RenderServiceOptions& daemon) {
  return named_preset(request).value_or(daemon.quality);
}

ResolvedQuality resolve_quality(const protocol::Render& request, const RenderServiceOptions& daemon,
                                const SceneQualityFacts& scene) {
  const gl::QualityPreset preset = request_preset(request, daemon);
  const bool named = named_preset(request).has_value();
  const gl::QualityKnobs knobs = gl::quality_knobs(preset);
  const gl::RenderMode mode = to_gl(request.mode);
  const bool gl_mode = mode != gl::RenderMode::Raytrace;
  ResolvedQuality q;
  if (gl::mode_uses_uv_buffer(mode)) q.max_direction_error = preset_direction_error(preset, named, daemon);
  q.mipmapped = daemon.mipmaps && knobs.trilinear_where_mipmapped;
  q.samples_per_axis = gl_mode ? knobs.samples_per_axis : 1;
  const protocol::Projection projection =
      request.preset_quality ? request.preset_quality->projection : protocol::Projection::Default;
  q.box_projection =
      resolve_box(request.box_projection, projection, knobs, scene, gl_mode && gl::mode_supports_box_projection(mode));
  if (request.preset_quality && request.preset_quality->samples_per_axis > 0 && gl_mode)
    q.samples_per_axis = static_cast<int>(request.preset_quality->samples_per_axis);
  else  // a preset's supersampling gives way for frames too large for it
    q.samples_per_axis = preset_samples_that_fit(request.width, request.height, q.samples_per_axis);
  if (request.quality) {
    const protocol::RenderQuality& asked = *request.quality;
    if (sets_direction_error(asked.flags)) q.max_direction_error = asked.max_direction_error;
    if (asked.texture_filter != protocol::TextureFilter::Default)
      q.mipmapped = asked.texture_filter == protocol::TextureFilter::Trilinear;
    q.reference_samples = asked.reference_samples > 1 ? static_cast<int>(asked.reference_samples) : 1;
  }
  q.mipmapped = q.mipmapped && daemon.mipmaps;  // quality_refusal refuses trilinear without chains first
  return q;
}

ResolvedUvQuality resolve_uv_quality(const protocol::GetUvs& request, const RenderServiceOptions& daemon,
                                     const SceneQualityFacts& scene) {
  const gl::QualityPreset preset = request_preset(request, daemon);
  const bool named = named_preset(request).has_value();
  ResolvedUvQuality q;
  q.max_direction_error = preset_direction_error(preset, named, daemon);
  if (request.quality && sets_direction_error(request.quality->flags))
    q.max_direction_error = request.quality->max_direction_error;
  const protocol::Projection projection =
      request.preset_quality ? request.preset_quality->projection : protocol::Projection::Default;
  q.box_projection = resolve_box(false, projection, gl::quality_knobs(preset), scene, true);
  return q;
}

gl::FrameOptions frame_options_for(const protocol::Render& m, const RenderServiceOptions& daemon,
                                   const SceneQualityFacts& scene, const MeshTopology& mirror_topology,
                                   const ObjectTransform& mirror_transform) {
  gl::FrameOptions frame;
  frame.mode = to_gl(m.mode);
  const ResolvedQuality quality = resolve_quality(m, daemon, scene);
  frame.box_projection = quality.box_projection;
  frame.mipmapped = quality.mipmapped;
  frame.samples_per_axis = quality.samples_per_axis;
  if (gl::mode_uses_uv_buffer(frame.mode)) {
    frame.uv.max_direction_error = quality.max_direction_error;
    frame.uv.cull_backfaces = backfaces_hidden(mirror_topology, mirror_transform, pose_of(m).eye);
  }
  return frame;
}

std::optional<std::string> quality_refusal(const protocol::Render& request, gl::RenderMode mode,
                                           const RenderServiceOptions& daemon, bool scene_has_room) {
  const std::string name(gl::mode_name(mode));
  const bool asks_box = request.box_projection ||
                        (request.preset_quality && request.preset_quality->projection == protocol::Projection::Box);
  if (asks_box && mode != gl::RenderMode::Raytrace && !gl::mode_supports_box_projection(mode))
    return "box projection does not apply to mode " + name;
  if (asks_box && !scene_has_room) return "box projection needs a room (select_scene.room)";
  if (request.preset_quality && request.preset_quality->samples_per_axis > 1 && mode == gl::RenderMode::Raytrace)
    return "samples_per_axis supersamples the GL modes; a trace takes reference_samples";
  if (!request.quality) return std::nullopt;
  const protocol::RenderQuality& q = *request.quality;
  if (sets_direction_error(q.flags) && q.max_direction_error > 0.0f && !gl::mode_uses_uv_buffer(mode))
    return "max_direction_error refines the UV buffer of atlas and atlas-proj, not mode " + name;
  if (q.texture_filter == protocol::TextureFilter::Trilinear) {
    if (!gl::mode_samples_environment_textures(mode))
      return "texture_filter trilinear: mode " + name + " samples no environment texture";
    if (!daemon.mipmaps) return "texture_filter trilinear needs mip chains: this daemon runs without --mipmaps";
  }
  if (q.reference_samples > 1 && mode != gl::RenderMode::Raytrace)
    return "reference_samples supersamples the ray tracer (mode raytrace), not mode " + name +
           " (version 4's samples_per_axis supersamples the GL modes)";
  return std::nullopt;
}

std::optional<std::string> uv_quality_refusal(const protocol::GetUvs& request, bool scene_has_room) {
  if (request.preset_quality && request.preset_quality->projection == protocol::Projection::Box && !scene_has_room)
    return "box projection needs a room (select_scene.room)";
  return std::nullopt;
}

std::optional<std::string> trace_rays_refusal(const protocol::Render& request) {
  if (!request.quality || request.quality->reference_samples <= 1) return std::nullopt;
  const uint64_t n = request.quality->reference_samples;
  const uint64_t rays = uint64_t{request.width} * request.height * n * n;
  if (rays <= kMaxSupersampledRays) return std::nullopt;
  return "a " + std::to_string(request.width) + "x" + std::to_string(request.height) + " trace at " +
         std::to_string(n) + "x" + std::to_string(n) + " rays per pixel is " + std::to_string(rays) +
         " rays, more than the " + std::to_string(kMaxSupersampledRays) + " a supersampled trace may cast";
}

uint64_t supersampled_target_bytes(uint32_t width, uint32_t height, int samples_per_axis) {
  if (samples_per_axis <= 1) return 0;
  const uint64_t n = static_cast<uint64_t>(samples_per_axis);
  return uint64_t{8} * width * height * n * n;
}

int preset_samples_that_fit(uint32_t width, uint32_t height, int samples_per_axis) {
  int n = samples_per_axis;
  while (n > 1 && (supersampled_target_bytes(width, height, n) > kMaxPresetSupersampledBytes ||
                   std::max(width, height) * static_cast<uint32_t>(n) > kMaxPresetSupersampledDimension))
    --n;
  return std::max(n, 1);
}

}  // namespace envmap::server
