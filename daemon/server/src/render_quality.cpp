#include "server/render_quality.h"

#include "server/wire_convert.h"

namespace envmap::server {

namespace {

bool sets_direction_error(uint32_t flags) { return (flags & protocol::kQualityDirectionErrorSet) != 0; }

}  // namespace

ResolvedQuality resolve_quality(const protocol::Render& request, const RenderServiceOptions& daemon) {
  ResolvedQuality q{.max_direction_error = daemon.max_direction_error, .mipmapped = daemon.mipmaps};
  if (!request.quality) return q;
  const protocol::RenderQuality& asked = *request.quality;
  if (sets_direction_error(asked.flags)) q.max_direction_error = asked.max_direction_error;
  if (asked.texture_filter != protocol::TextureFilter::Default)
    q.mipmapped = asked.texture_filter == protocol::TextureFilter::Trilinear;
  q.reference_samples = asked.reference_samples > 1 ? static_cast<int>(asked.reference_samples) : 1;
  q.mipmapped = q.mipmapped && daemon.mipmaps;  // quality_refusal refuses trilinear without chains first
  return q;
}

float resolve_direction_error(const protocol::GetUvs& request, const RenderServiceOptions& daemon) {
  if (request.quality && sets_direction_error(request.quality->flags)) return request.quality->max_direction_error;
  return daemon.max_direction_error;
}

gl::FrameOptions frame_options_for(const protocol::Render& m, const RenderServiceOptions& daemon,
                                   const MeshTopology& mirror_topology, const ObjectTransform& mirror_transform) {
  gl::FrameOptions frame;
  frame.mode = to_gl(m.mode);
  frame.box_projection = m.box_projection;
  const ResolvedQuality quality = resolve_quality(m, daemon);
  frame.mipmapped = quality.mipmapped;
  if (gl::mode_uses_uv_buffer(frame.mode)) {
    frame.uv.max_direction_error = quality.max_direction_error;
    frame.uv.cull_backfaces = backfaces_hidden(mirror_topology, mirror_transform, pose_of(m).eye);
  }
  return frame;
}

std::optional<std::string> quality_refusal(const protocol::Render& request, gl::RenderMode mode,
                                           const RenderServiceOptions& daemon) {
  if (!request.quality) return std::nullopt;
  const protocol::RenderQuality& q = *request.quality;
  const std::string name(gl::mode_name(mode));
  if (sets_direction_error(q.flags) && q.max_direction_error > 0.0f && !gl::mode_uses_uv_buffer(mode))
    return "max_direction_error refines the UV buffer of atlas and atlas-proj, not mode " + name;
  if (q.texture_filter == protocol::TextureFilter::Trilinear) {
    if (!gl::mode_samples_environment_textures(mode))
      return "texture_filter trilinear: mode " + name + " samples no environment texture";
    if (!daemon.mipmaps) return "texture_filter trilinear needs mip chains: this daemon runs without --mipmaps";
  }
  if (q.reference_samples > 1 && mode != gl::RenderMode::Raytrace)
    return "reference_samples supersamples the ray tracer (mode raytrace), not mode " + name;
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

}  // namespace envmap::server
