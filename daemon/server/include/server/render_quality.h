// What a request's quality comes to (SPEC.md §5.6, §5.8). A request starts from a quality preset
// (gl/quality_preset.h): its own (version 4) or the daemon's (--quality, [atlas] quality; what
// version 1 to 3 requests get). The daemon's --max-direction-error overrides its own preset's bound;
// a version 3 request's fields (a bound with direction_error_set, a texture filter other than
// default) and a version 4 request's projection and samples override whichever preset applies.
// Kept apart from the handler and the workers, which all need it: the handler refuses what cannot
// be drawn before anything is queued, the GL and UV threads derive the same frame from it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "geometry/mesh_topology.h"
#include "geometry/transform.h"
#include "gl/quality_preset.h"
#include "gl/render_mode.h"
#include "gl/renderer.h"
#include "protocol/messages.h"
#include "server/render_service.h"

namespace envmap::server {

// A supersampled trace (reference_samples above 1) may cast at most this many primary rays,
// width * height * samples^2: 2^25 is a 512x512 frame at 8x8, 1920x1080 at 4x4 (about 3 s on the
// 2-core CI machine). One ray per pixel stays bounded by max_image_dimension alone, as in version 2.
inline constexpr uint64_t kMaxSupersampledRays = uint64_t{1} << 25;

// What the scene offers that a preset's rules depend on: whether the environment was captured in
// the scene's box room (the built-in room, captured again by each select_scene of it), which makes
// box projection exact; uploaded faces and panoramas are at infinity.
struct SceneQualityFacts {
  bool environment_in_room = false;
};

struct ResolvedQuality {
  float max_direction_error = 0.0f;  // texels; 0 = off (atlas modes only)
  bool mipmapped = false;            // sample the mip chains (trilinear); never without them
  int reference_samples = 1;         // raytrace: N x N rays per pixel
  int samples_per_axis = 1;          // GL modes: N x N samples per pixel (a preset's: preset_samples_that_fit)
  bool box_projection = false;       // for modes that take it
};

// The preset a request starts from: its own when it names one (version 4), else the daemon's.
gl::QualityPreset request_preset(const protocol::Render& request, const RenderServiceOptions& daemon);
gl::QualityPreset request_preset(const protocol::GetUvs& request, const RenderServiceOptions& daemon);

ResolvedQuality resolve_quality(const protocol::Render& request, const RenderServiceOptions& daemon,
                                const SceneQualityFacts& scene);

// get_uvs's refinement bound and box projection, resolved as a render's.
struct ResolvedUvQuality {
  float max_direction_error = 0.0f;
  bool box_projection = false;
};
ResolvedUvQuality resolve_uv_quality(const protocol::GetUvs& request, const RenderServiceOptions& daemon,
                                     const SceneQualityFacts& scene);

// The frame a GL render draws: its mode and resolved quality, and (atlas modes) back faces left out
// where they cannot reach a pixel, a closed mirror seen from outside (mesh_topology.h: the close-up
// then samples, and a camera captures, fewer faces). The UV thread and the GL thread both derive
// it, so the buffer the one makes is the one the other would.
gl::FrameOptions frame_options_for(const protocol::Render& request, const RenderServiceOptions& daemon,
                                   const SceneQualityFacts& scene, const MeshTopology& mirror_topology,
                                   const ObjectTransform& mirror_transform);

// Why the request's own quality cannot be drawn in its mode by this daemon (unsupported_mode), or
// nothing: refinement outside the atlas modes, trilinear sampling of a texture the daemon has no
// mip chain for (or in a mode that samples none), reference_samples outside raytrace and
// samples_per_axis in it, box projection where the mode or the scene has none.
std::optional<std::string> quality_refusal(const protocol::Render& request, gl::RenderMode mode,
                                           const RenderServiceOptions& daemon, bool scene_has_room);
std::optional<std::string> uv_quality_refusal(const protocol::GetUvs& request, bool scene_has_room);

// Why a supersampled trace is too much work (limit_exceeded), or nothing.
std::optional<std::string> trace_rays_refusal(const protocol::Render& request);

// The bytes of the supersampled target a GL frame of this size draws into (colour and depth, 8 a
// sample), 0 at one sample per pixel.
uint64_t supersampled_target_bytes(uint32_t width, uint32_t height, int samples_per_axis);

// A preset's samples per axis lowered until the supersampled target stays within
// kMaxPresetSupersampledBytes and kMaxPresetSupersampledDimension: a 4K frame at the balanced preset
// is drawn at one sample per pixel rather than refused for the 265 MB its 2x2 target would take. A
// request's own samples_per_axis is not lowered (the budget and the GL limits decide it).
inline constexpr uint64_t kMaxPresetSupersampledBytes = uint64_t{64} << 20;  // 1080p at 2x2: 63.3 MiB
inline constexpr uint32_t kMaxPresetSupersampledDimension = 8192;            // GL_MAX_RENDERBUFFER_SIZE of most GPUs
int preset_samples_that_fit(uint32_t width, uint32_t height, int samples_per_axis);

}  // namespace envmap::server
