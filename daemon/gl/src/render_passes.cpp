#include "render_passes.h"

#include <string>
#include <vector>

#include "gl/shader_program.h"
#include "shaders.h"

namespace envmap::gl {
namespace {

namespace sh = shaders;

// A uniform the shader must have, and where its location goes.
struct UniformSlot {
  const char* name;
  GLint* location;
};

// One pass: its program, linked with the shared attribute layout; its uniforms, the first missing
// one failing the link; its one sampler, bound to texture unit 0 for good.
struct PassSpec {
  const char* name;
  const char* vs;
  const char* fs;
  GLuint* program;
  std::vector<UniformSlot> uniforms;
  const char* sampler;
};

Status link_pass(const GlApi& gl, const PassSpec& p) {
  Result<GLuint> program = build_program(gl, p.name, p.vs, p.fs,
                                         {{sh::kAttrPosition, "a_position"},
                                          {sh::kAttrNormal, "a_normal"},
                                          {sh::kAttrUv, "a_uv"},
                                          {sh::kAttrUvq, "a_uvq"},
                                          {sh::kAttrReflection, "a_reflection"}});
  if (!program) return program.error();
  *p.program = program.value();
  auto locate = [&](const char* uniform, GLint& out) -> Status {
    out = gl.GetUniformLocation(*p.program, uniform);
    if (out < 0) return Error{"program " + std::string(p.name) + ": no uniform " + uniform};
    return ok_status();
  };
  for (const UniformSlot& u : p.uniforms)
    if (Status s = locate(u.name, *u.location); !s) return s;
  GLint sampler = -1;
  if (Status s = locate(p.sampler, sampler); !s) return s;
  gl.UseProgram(*p.program);
  gl.Uniform1i(sampler, 0);
  return ok_status();
}

Status link_all(const GlApi& gl, RenderPasses& r) {
  BackgroundPass& bc = r.background_cube;
  BackgroundPass& ba = r.background_atlas;
  CubePixelPass& cp = r.cube_pixel;
  SpherePass& sp = r.sphere;
  const PassSpec specs[] = {
      {"background-cube",
       sh::kBackgroundVertex,
       sh::kBackgroundCubeFragment,
       &bc.program,
       {{"u_view_proj", &bc.view_proj}, {"u_capture_centre", &bc.capture_centre}},
       "u_cube"},
      {"background-atlas",
       sh::kBackgroundVertex,
       sh::kBackgroundAtlasFragment,
       &ba.program,
       {{"u_view_proj", &ba.view_proj},
        {"u_capture_centre", &ba.capture_centre},
        {"u_face0", &ba.face_origin[0]},
        {"u_face1", &ba.face_origin[1]},
        {"u_face2", &ba.face_origin[2]},
        {"u_face3", &ba.face_origin[3]},
        {"u_face4", &ba.face_origin[4]},
        {"u_face5", &ba.face_origin[5]},
        {"u_face_extent", &ba.face_extent}},
       "u_atlas"},
      {"atlas",
       sh::kAtlasVertex,
       sh::kAtlasAffineFragment,
       &r.atlas_affine.program,
       {{"u_view_proj", &r.atlas_affine.view_proj}},
       "u_atlas"},
      {"atlas-proj",
       sh::kAtlasVertex,
       sh::kAtlasProjectiveFragment,
       &r.atlas_projective.program,
       {{"u_view_proj", &r.atlas_projective.view_proj}},
       "u_atlas"},
      {"cubemap-vertex",
       sh::kCubeVertexVertex,
       sh::kCubeVertexFragment,
       &r.cube_vertex.program,
       {{"u_view_proj", &r.cube_vertex.view_proj}},
       "u_cube"},
      {"cubemap-pixel",
       sh::kCubePixelVertex,
       sh::kCubePixelFragment,
       &cp.program,
       {{"u_view_proj", &cp.view_proj},
        {"u_eye", &cp.eye},
        {"u_box_enabled", &cp.box_enabled},
        {"u_box_min", &cp.box_min},
        {"u_box_max", &cp.box_max},
        {"u_box_centre", &cp.box_centre}},
       "u_cube"},
      {"spheremap",
       sh::kSphereVertex,
       sh::kSphereFragment,
       &sp.program,
       {{"u_view_proj", &sp.view_proj}, {"u_view", &sp.view}, {"u_view_rotation", &sp.view_rotation}},
       "u_sphere"},
  };
  for (const PassSpec& p : specs)
    if (Status s = link_pass(gl, p); !s) return s;
  for (size_t i = 0; i < r.resolve.size(); ++i) {
    const int n = static_cast<int>(i) + 2;
    const std::string name = "resolve-" + std::to_string(n) + "x" + std::to_string(n);
    const std::string fragment = "#define N " + std::to_string(n) + "\n" + sh::kResolveFragment;
    ResolvePass& pass = r.resolve[i];
    const PassSpec spec{name.c_str(),  sh::kResolveVertex,         fragment.c_str(),
                        &pass.program, {{"u_texel", &pass.texel}}, "u_samples"};
    if (Status s = link_pass(gl, spec); !s) return s;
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
  for (GLuint* p : {&background_cube.program, &background_atlas.program, &atlas_affine.program,
                    &atlas_projective.program, &cube_vertex.program, &cube_pixel.program, &sphere.program}) {
    if (*p != 0) gl.DeleteProgram(*p);
    *p = 0;
  }
  for (ResolvePass& pass : resolve) {
    if (pass.program != 0) gl.DeleteProgram(pass.program);
    pass = {};
  }
}

}  // namespace envmap::gl
