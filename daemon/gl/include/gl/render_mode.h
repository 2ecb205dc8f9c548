// The render modes of the comparison (issue: "Render modes"), all of the same scene, pose and size.
#pragma once

#include <array>
#include <string_view>

#include "common/render_modes.h"
#include "common/result.h"

namespace envmap::gl {

// The modes of common/render_modes.h (each one's meaning is there), in its order.
enum class RenderMode {
#define ENVMAP_GL_RENDER_MODE(Enumerator, name) Enumerator,
  ENVMAP_RENDER_MODES(ENVMAP_GL_RENDER_MODE)
#undef ENVMAP_GL_RENDER_MODE
};

#define ENVMAP_GL_RENDER_MODE_VALUE(Enumerator, name) RenderMode::Enumerator,
inline constexpr std::array kAllRenderModes = {ENVMAP_RENDER_MODES(ENVMAP_GL_RENDER_MODE_VALUE)};
#undef ENVMAP_GL_RENDER_MODE_VALUE

std::string_view mode_name(RenderMode mode);  // "atlas", "atlas-proj", "cubemap-vertex", ...
Result<RenderMode> parse_mode(std::string_view name);
// Box projection exists for the CPU-UV modes and cubemap-pixel (and is inherent in raytrace).
bool mode_supports_box_projection(RenderMode mode);
// The modes drawn from a UV buffer (atlas, atlas-proj): what refinement and back-face culling of the
// buffer apply to.
bool mode_uses_uv_buffer(RenderMode mode);
// The modes that sample the environment textures, the atlas or the cube map (so a texture filter
// means something to them): the UV-buffer modes and both cube-map modes.
bool mode_samples_environment_textures(RenderMode mode);

}  // namespace envmap::gl
