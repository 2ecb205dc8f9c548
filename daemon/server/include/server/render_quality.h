// What a request's quality comes to (SPEC.md §5.6, §5.8): the daemon's settings (--mipmaps,
// --max-direction-error) for version 1 and 2 requests and for the fields a version 3 request leaves
// to it, else the request's own. Kept apart from the handler and the worker, which both need it:
// the handler refuses what cannot be drawn before anything is queued, the worker draws what is left.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "geometry/mesh_topology.h"
#include "geometry/transform.h"
#include "gl/render_mode.h"
#include "gl/renderer.h"
#include "protocol/messages.h"
#include "server/render_service.h"

namespace envmap::server {

// A supersampled trace (reference_samples above 1) may cast at most this many primary rays,
// width * height * samples^2: 2^25 is a 512x512 frame at 8x8, 1920x1080 at 4x4 (about 3 s on the
// 2-core CI machine). One ray per pixel stays bounded by max_image_dimension alone, as in version 2.
inline constexpr uint64_t kMaxSupersampledRays = uint64_t{1} << 25;

struct ResolvedQuality {
  float max_direction_error = 0.0f;  // texels; 0 = off
  bool mipmapped = false;            // sample the mip chains (trilinear); never without them
  int reference_samples = 1;         // raytrace: N x N rays per pixel
};

ResolvedQuality resolve_quality(const protocol::Render& request, const RenderServiceOptions& daemon);
float resolve_direction_error(const protocol::GetUvs& request, const RenderServiceOptions& daemon);

// The frame a GL render draws: its mode, box projection and resolved quality, and (atlas modes) back
// faces left out where they cannot reach a pixel, a closed mirror seen from outside (mesh_topology.h:
// the close-up then samples, and a camera captures, fewer faces). The UV thread and the GL thread
// both derive it, so the buffer the one makes is the one the other would.
gl::FrameOptions frame_options_for(const protocol::Render& request, const RenderServiceOptions& daemon,
                                   const MeshTopology& mirror_topology, const ObjectTransform& mirror_transform);

// Why the request's own quality cannot be drawn in its mode by this daemon (unsupported_mode), or
// nothing: refinement outside the atlas modes, trilinear sampling of a texture the daemon has no
// mip chain for (or in a mode that samples none), supersampling outside raytrace.
std::optional<std::string> quality_refusal(const protocol::Render& request, gl::RenderMode mode,
                                           const RenderServiceOptions& daemon);

// Why a supersampled trace is too much work (limit_exceeded), or nothing.
std::optional<std::string> trace_rays_refusal(const protocol::Render& request);

}  // namespace envmap::server
