#include "render_passes.h"

#include <string>

#include "gl/shader_program.h"
#include "shaders.h"

namespace envmap::gl {
namespace {

namespace sh = shaders;

// Links one program with the shared attribute layout; then `uniforms` resolve names in it.
class Linker {
 public:
  Linker(const GlApi& gl, const char* name) : gl_(gl), name_(name) {}

  Status program(const char* vs, const char* fs, GLuint& out) {
    Result<GLuint> p = build_program(gl_, name_, vs, fs,
                                     {{sh::kAttrPosition, "a_position"}, {sh::kAttrNormal, "a_normal"},
                                      {sh::kAttrUv, "a_uv"}, {sh::kAttrUvq, "a_uvq"}, {sh::kAttrReflection, "a_reflection"}});
    if (!p) return p.error();
    out = program_ = p.value();
    gl_.UseProgram(program_);
    return ok_status();
  }
  // The location of a uniform the shader must have; the first missing one fails the link.
  GLint uniform(const char* uniform_name) {
    const GLint location = gl_.GetUniformLocation(program_, uniform_name);
    if (location < 0 && missing_.empty()) missing_ = uniform_name;
    return location;
  }
  // A sampler: bound to texture unit 0 for good.
  void sampler(const char* uniform_name) { gl_.Uniform1i(uniform(uniform_name), 0); }
  Status done() const {
    if (!missing_.empty()) return Error{"program " + std::string(name_) + ": no uniform " + missing_};
    return ok_status();
  }

 private:
  const GlApi& gl_;
  const char* name_;
  GLuint program_ = 0;
  std::string missing_;
};

Status link_background(const GlApi& gl, const char* name, const char* fs, bool atlas, BackgroundPass& p) {
  Linker l(gl, name);
  if (Status s = l.program(sh::kBackgroundVertex, fs, p.program); !s) return s;
  p.view_proj = l.uniform("u_view_proj");
  p.capture_centre = l.uniform("u_capture_centre");
  if (atlas) {
    l.sampler("u_atlas");
    static const char* const kFaceUniforms[6] = {"u_face0", "u_face1", "u_face2", "u_face3", "u_face4", "u_face5"};
    for (size_t f = 0; f < 6; ++f) p.face_origin[f] = l.uniform(kFaceUniforms[f]);
    p.face_extent = l.uniform("u_face_extent");
  } else {
    l.sampler("u_cube");
  }
  return l.done();
}

Status link_atlas(const GlApi& gl, const char* name, const char* fs, AtlasPass& p) {
  Linker l(gl, name);
  if (Status s = l.program(sh::kAtlasVertex, fs, p.program); !s) return s;
  p.view_proj = l.uniform("u_view_proj");
  l.sampler("u_atlas");
  return l.done();
}

Status link_all(const GlApi& gl, RenderPasses& r) {
  if (Status s = link_background(gl, "background-cube", sh::kBackgroundCubeFragment, false, r.background_cube); !s) return s;
  if (Status s = link_background(gl, "background-atlas", sh::kBackgroundAtlasFragment, true, r.background_atlas); !s) return s;
  if (Status s = link_atlas(gl, "atlas", sh::kAtlasAffineFragment, r.atlas_affine); !s) return s;
  if (Status s = link_atlas(gl, "atlas-proj", sh::kAtlasProjectiveFragment, r.atlas_projective); !s) return s;
  {
    Linker l(gl, "cubemap-vertex");
    if (Status s = l.program(sh::kCubeVertexVertex, sh::kCubeVertexFragment, r.cube_vertex.program); !s) return s;
    r.cube_vertex.view_proj = l.uniform("u_view_proj");
    l.sampler("u_cube");
    if (Status s = l.done(); !s) return s;
  }
  {
    Linker l(gl, "cubemap-pixel");
    CubePixelPass& p = r.cube_pixel;
    if (Status s = l.program(sh::kCubePixelVertex, sh::kCubePixelFragment, p.program); !s) return s;
    p.view_proj = l.uniform("u_view_proj");
    p.eye = l.uniform("u_eye");
    p.box_enabled = l.uniform("u_box_enabled");
    p.box_min = l.uniform("u_box_min");
    p.box_max = l.uniform("u_box_max");
    p.box_centre = l.uniform("u_box_centre");
    l.sampler("u_cube");
    if (Status s = l.done(); !s) return s;
  }
  {
    Linker l(gl, "spheremap");
    SpherePass& p = r.sphere;
    if (Status s = l.program(sh::kSphereVertex, sh::kSphereFragment, p.program); !s) return s;
    p.view_proj = l.uniform("u_view_proj");
    p.view = l.uniform("u_view");
    p.view_rotation = l.uniform("u_view_rotation");
    l.sampler("u_sphere");
    if (Status s = l.done(); !s) return s;
  }
  gl.UseProgram(0);
  return ok_status();
}

}  // namespace

Status RenderPasses::link(const GlApi& gl) {
  Status s = link_all(gl, *this);
  if (!s) release(gl);
  return s;
}

void RenderPasses::release(const GlApi& gl) {
  for (GLuint* p : {&background_cube.program, &background_atlas.program, &atlas_affine.program, &atlas_projective.program,
                    &cube_vertex.program, &cube_pixel.program, &sphere.program}) {
    if (*p != 0) gl.DeleteProgram(*p);
    *p = 0;
  }
}

}  // namespace envmap::gl
