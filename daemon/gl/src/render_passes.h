// The renderer's GL programs, one per pass, each linked once with its uniforms looked up then: a
// frame sets uniforms by location, never by name (glGetUniformLocation is a string search in the
// driver, and a frame sets about twenty uniforms), and a uniform a shader lacks fails
// the link with its name instead of being skipped silently on every frame. Samplers read texture
// unit 0, set once at link.
#pragma once

#include <array>

#include "common/result.h"
#include "gl/gl_api.h"
#include "gl/renderer.h"

namespace envmap::gl {

// The room's walls behind the mirror: from the cube map, or from the atlas (the atlas modes draw
// with plain 2D texturing throughout), which needs each face's inner-rectangle origin and size.
struct BackgroundPass {
  GLuint program = 0;
  GLint view_proj = -1, capture_centre = -1;
  std::array<GLint, 6> face_origin{-1, -1, -1, -1, -1, -1};  // atlas variant only
  GLint face_extent = -1;                                    // atlas variant only
};

// atlas (affine UVs) and atlas-proj (projective): the CPU's UV buffer over the atlas.
struct AtlasPass {
  GLuint program = 0;
  GLint view_proj = -1;
};

// cubemap-vertex: per-vertex reflections from the CPU, interpolated into the cube map.
struct CubeVertexPass {
  GLuint program = 0;
  GLint view_proj = -1;
};

// cubemap-pixel: the reflection per pixel, box-projected when enabled.
struct CubePixelPass {
  GLuint program = 0;
  GLint view_proj = -1, eye = -1, box_enabled = -1, box_min = -1, box_max = -1, box_centre = -1;
};

// spheremap: the classic eye-space sphere map, rebuilt per view rotation.
struct SpherePass {
  GLuint program = 0;
  GLint view_proj = -1, view = -1, view_rotation = -1;
};

// The supersampled frame's resolve into the frame's own target: one program per samples-per-axis
// count N = 2 .. kMaxFrameSamplesPerAxis (resolve[N - 2]).
struct ResolvePass {
  GLuint program = 0;
  GLint texel = -1;
};

struct RenderPasses {
  BackgroundPass background_cube, background_atlas;
  AtlasPass atlas_affine, atlas_projective;
  CubeVertexPass cube_vertex;
  CubePixelPass cube_pixel;
  SpherePass sphere;
  std::array<ResolvePass, kMaxFrameSamplesPerAxis - 1> resolve;

  // Compiles and links every program and looks up its uniforms; on failure, deletes what it made.
  Status link(const GlApi& gl);
  void release(const GlApi& gl);
};

}  // namespace envmap::gl
