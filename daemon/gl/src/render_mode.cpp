#include "gl/render_mode.h"

#include "common/enum_names.h"

namespace envmap::gl {

namespace {

// The names of envmap-render's --mode: the wire's (common/render_modes.h).
constexpr EnumName<RenderMode> kModeNames[] = {ENVMAP_RENDER_MODES(ENVMAP_RENDER_MODE_NAME)};
static_assert(std::size(kModeNames) == kAllRenderModes.size());

}  // namespace

std::string_view mode_name(RenderMode mode) { return name_of(kModeNames, mode, "?"); }

Result<RenderMode> parse_mode(std::string_view name) { return parse_name(kModeNames, name, "render mode"); }

bool mode_supports_box_projection(RenderMode mode) { return mode_samples_environment_textures(mode); }

bool mode_uses_uv_buffer(RenderMode mode) { return mode == RenderMode::Atlas || mode == RenderMode::AtlasProj; }

bool mode_samples_environment_textures(RenderMode mode) {
  return mode_uses_uv_buffer(mode) || mode == RenderMode::CubemapVertex || mode == RenderMode::CubemapPixel;
}

}  // namespace envmap::gl
