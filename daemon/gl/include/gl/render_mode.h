// The render modes of the comparison (issue: "Render modes"), all of the same scene, pose and size.
#pragma once

#include <array>
#include <string_view>

#include "common/result.h"

namespace envmap::gl {

enum class RenderMode {
  Atlas,          // the paper: CPU clipping, affine atlas UVs, plain 2D texture
  AtlasProj,      // CPU clipping, projective (u q, v q, q) UVs through texture2DProj
  CubemapVertex,  // per-vertex reflection vectors (CPU) into a native cube map
  CubemapPixel,   // per-pixel reflect() in the fragment shader, native cube map
  Spheremap,      // classic eye-space sphere-map texgen, its map made from the cube faces
  Raytrace,       // the CPU reference (raytracer.h)
};

inline constexpr std::array<RenderMode, 6> kAllRenderModes = {RenderMode::Atlas,         RenderMode::AtlasProj,
                                                              RenderMode::CubemapVertex, RenderMode::CubemapPixel,
                                                              RenderMode::Spheremap,     RenderMode::Raytrace};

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
