#include "gl/render_mode.h"

#include <string>

namespace envmap::gl {

std::string_view mode_name(RenderMode mode) {
  switch (mode) {
    case RenderMode::Atlas: return "atlas";
    case RenderMode::AtlasProj: return "atlas-proj";
    case RenderMode::CubemapVertex: return "cubemap-vertex";
    case RenderMode::CubemapPixel: return "cubemap-pixel";
    case RenderMode::Spheremap: return "spheremap";
    case RenderMode::Raytrace: return "raytrace";
  }
  return "?";
}

Result<RenderMode> parse_mode(std::string_view name) {
  for (RenderMode m : kAllRenderModes)
    if (mode_name(m) == name) return m;
  std::string known;
  for (RenderMode m : kAllRenderModes) known += (known.empty() ? "" : ", ") + std::string(mode_name(m));
  return Error{"unknown render mode '" + std::string(name) + "' (known: " + known + ")"};
}

bool mode_supports_box_projection(RenderMode mode) { return mode_samples_environment_textures(mode); }

bool mode_uses_uv_buffer(RenderMode mode) { return mode == RenderMode::Atlas || mode == RenderMode::AtlasProj; }

bool mode_samples_environment_textures(RenderMode mode) {
  return mode_uses_uv_buffer(mode) || mode == RenderMode::CubemapVertex || mode == RenderMode::CubemapPixel;
}

}  // namespace envmap::gl
