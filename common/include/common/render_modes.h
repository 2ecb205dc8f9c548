// The render modes of the comparison, listed once for the two enums that carry them: the wire's
// (protocol::RenderMode, whose values are this order, 0 to 5: SPEC.md §4) and the renderer's
// (gl::RenderMode). Both name a mode by the same word, on the wire's error details and on
// envmap-render's --mode, so the names live here too. X(Enumerator, "name"):
#pragma once

// clang-format off
#define ENVMAP_RENDER_MODES(X)                                                                       \
  X(Atlas, "atlas")                  /* the paper: CPU clipping, affine atlas UVs, plain 2D texture */ \
  X(AtlasProj, "atlas-proj")         /* CPU clipping, projective (u q, v q, q) UVs (texture2DProj) */  \
  X(CubemapVertex, "cubemap-vertex") /* per-vertex reflection vectors (CPU) into a native cube map */  \
  X(CubemapPixel, "cubemap-pixel")   /* per-pixel reflect() in the fragment shader, native cube map */ \
  X(Spheremap, "spheremap")          /* classic eye-space sphere-map texgen, its map from the faces */ \
  X(Raytrace, "raytrace")            /* the CPU reference (geometry/raytracer.h) */
// clang-format on

// The rows of an EnumName table (common/enum_names.h) for an enum declared from the list:
//   constexpr EnumName<RenderMode> names[] = {ENVMAP_RENDER_MODES(ENVMAP_RENDER_MODE_NAME)};
#define ENVMAP_RENDER_MODE_NAME(Enumerator, name) {RenderMode::Enumerator, name},
