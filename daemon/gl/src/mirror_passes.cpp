// The passes of a frame after its set-up (renderer.cpp: target, state, matrices): the room's walls,
// then the mirror in the frame's mode, one function per mode. Each sets all the GL state it draws
// with, by the uniform locations its pass resolved at link time (render_passes.h).
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <string>

#include "gl/sphere_map.h"
#include "renderer_gpu.h"
#include "shaders.h"

namespace envmap::gl {

namespace sh = shaders;

namespace {

// Mesh vertices between cancel polls in cubemap-vertex's reflections (well under a millisecond).
constexpr size_t kVerticesPerPoll = 4096;

void attrib(const GlApi& gl, GLuint location, GLint size, GLsizei stride, size_t offset) {
  gl.VertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(offset));
  gl.EnableVertexAttribArray(location);
}

}  // namespace

void Renderer::draw_background(const FrameSetup& f) {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  // The room's walls, from the atlas (atlas modes: plain 2D texturing throughout) or the cube map
  // (the others).
  const bool atlas_family = mode_uses_uv_buffer(f.frame.mode);
  const BackgroundPass& bg = atlas_family ? g.passes.background_atlas : g.passes.background_cube;
  gl.UseProgram(bg.program);
  set_mat4(gl, bg.view_proj, f.view_proj);
  set_vec3(gl, bg.capture_centre, environment_.room.capture_centre);
  if (atlas_family) {
    const AtlasLayout& layout = g.atlas.layout();
    gl.BindTexture(GL_TEXTURE_2D, g.atlas.texture());
    for (CubeFace face : kAllCubeFaces) {
      const glm::vec2 o = layout.atlas_uv(face, glm::vec2(0.0f));
      gl.Uniform2fv(bg.face_origin[static_cast<size_t>(face_index(face))], 1, glm::value_ptr(o));
    }
    const glm::vec2 extent(static_cast<float>(layout.face_size) / static_cast<float>(layout.width()),
                           static_cast<float>(layout.face_size) / static_cast<float>(layout.height()));
    gl.Uniform2fv(bg.face_extent, 1, glm::value_ptr(extent));
  } else {
    gl.BindTexture(GL_TEXTURE_CUBE_MAP, g.cube.texture());
  }
  gl.BindBuffer(GL_ARRAY_BUFFER, g.room_vbo);
  gl.VertexAttribPointer(sh::kAttrPosition, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  gl.EnableVertexAttribArray(sh::kAttrPosition);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.room_ibo);
  gl.DrawElements(GL_TRIANGLES, 36, GL_UNSIGNED_SHORT, nullptr);
}

Status Renderer::draw_mirror(const FrameSetup& f) {
  switch (f.frame.mode) {
    case RenderMode::Atlas:
    case RenderMode::AtlasProj: return draw_atlas_mirror(f);
    case RenderMode::CubemapVertex: return draw_cube_vertex_mirror(f);
    case RenderMode::CubemapPixel: draw_cube_pixel_mirror(f); return ok_status();
    case RenderMode::Spheremap: draw_sphere_mirror(f); return ok_status();
    case RenderMode::Raytrace: break;  // refused in render()
  }
  return ok_status();
}

void Renderer::draw_mesh_with(GLuint vbo, GLuint second_attribute) {
  // A buffer that interleaves each vertex's position with one more vec3 (its normal or its
  // reflection: 24 bytes a vertex), over the mesh's own indices.
  const GlApi& gl = context_->gl();
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
  attrib(gl, sh::kAttrPosition, 3, 24, 0);
  attrib(gl, second_attribute, 3, 24, 12);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu_->mirror_ibo);
  gl.DrawElements(GL_TRIANGLES, gpu_->mirror_index_count, GL_UNSIGNED_INT, nullptr);
}

Status Renderer::draw_atlas_mirror(const FrameSetup& f) {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  Result<UvLease> uvs = frame_uv_buffer(f.pose, f.frame);
  if (!uvs) return uvs.error();
  drawn_uv_ = std::move(uvs.value());
  const UvBuffer& uv_buffer = drawn_uv_.buffer();
  const AtlasPass& pass = f.frame.mode == RenderMode::Atlas ? g.passes.atlas_affine : g.passes.atlas_projective;
  gl.UseProgram(pass.program);
  set_mat4(gl, pass.view_proj, f.view_proj);
  gl.BindTexture(GL_TEXTURE_2D, g.atlas.texture());
  if (g.uv_uploaded != drawn_uv_.serial()) {  // a reused buffer is on the GPU already
    const UvLimits& limits = f.frame.uv_limits;
    g.uv_vbo.upload(gl, GL_ARRAY_BUFFER, uv_buffer.vertices.data(),
                    static_cast<GLsizeiptr>(uv_buffer.vertices.size() * sizeof(UvVertex)),
                    bytes_within(limits.max_vertices, sizeof(UvVertex)));
    g.uv_ibo.upload(gl, GL_ELEMENT_ARRAY_BUFFER, uv_buffer.indices.data(),
                    static_cast<GLsizeiptr>(uv_buffer.indices.size() * sizeof(uint32_t)),
                    bytes_within(limits.max_indices, sizeof(uint32_t)));
    g.uv_uploaded = drawn_uv_.serial();
  }
  gl.BindBuffer(GL_ARRAY_BUFFER, g.uv_vbo.name);
  attrib(gl, sh::kAttrPosition, 3, sizeof(UvVertex), offsetof(UvVertex, position));
  attrib(gl, sh::kAttrUv, 2, sizeof(UvVertex), offsetof(UvVertex, uv));
  attrib(gl, sh::kAttrUvq, 3, sizeof(UvVertex), offsetof(UvVertex, uvq));
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.uv_ibo.name);
  gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(uv_buffer.indices.size()), GL_UNSIGNED_INT, nullptr);
  return ok_status();
}

Status Renderer::draw_cube_vertex_mirror(const FrameSetup& f) {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  // World positions and per-vertex reflections (reflection.h), recomputed for this eye.
  const glm::mat4& model = transform_.model();
  const glm::mat3& nm = transform_.normal_matrix();
  const FrameClock::time_point cpu_start = FrameClock::now();
  const size_t nv = mesh_.vertex_count();
  const UvLimits& limits = f.frame.uv_limits;
  if (nv > limits.max_vertices)
    return Error{"cubemap-vertex: more than max_vertices = " + std::to_string(limits.max_vertices) +
                     " vertices (the mirror has " + std::to_string(nv) + ")",
                 ErrorKind::LimitExceeded};
  vertex_scratch_.resize(nv * 6);
  for (size_t b = 0; b < nv; b += kVerticesPerPoll) {
    if (stop_requested(limits.cancel)) return Error{"cubemap-vertex reflections cancelled", ErrorKind::Cancelled};
    for (size_t i = b, end = std::min(nv, b + kVerticesPerPoll); i < end; ++i) {
      const glm::vec3 x = glm::vec3(model * glm::vec4(mesh_.positions[i], 1.0f));
      const glm::vec3 n = glm::normalize(nm * mesh_.normals[i]);
      // The same per-vertex directions as the UV generator's, so atlas-proj and this mode agree.
      glm::vec3 r(0.0f, 0.0f, 1.0f);
      if (!lookup_direction(x, n, f.pose.eye, f.use_box ? &f.box : nullptr, r)) r = n;
      std::copy_n(glm::value_ptr(x), 3, &vertex_scratch_[i * 6]);
      std::copy_n(glm::value_ptr(r), 3, &vertex_scratch_[i * 6 + 3]);
    }
  }
  timings_.cpu_ms = ms_since(cpu_start);
  g.reflection_vbo.upload(gl, GL_ARRAY_BUFFER, vertex_scratch_.data(),
                          static_cast<GLsizeiptr>(vertex_scratch_.size() * sizeof(float)));
  gl.UseProgram(g.passes.cube_vertex.program);
  set_mat4(gl, g.passes.cube_vertex.view_proj, f.view_proj);
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, g.cube.texture());
  draw_mesh_with(g.reflection_vbo.name, sh::kAttrReflection);
  return ok_status();
}

void Renderer::draw_cube_pixel_mirror(const FrameSetup& f) {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  const CubePixelPass& pass = g.passes.cube_pixel;
  gl.UseProgram(pass.program);
  set_mat4(gl, pass.view_proj, f.view_proj);
  set_vec3(gl, pass.eye, f.pose.eye);
  gl.Uniform1f(pass.box_enabled, f.use_box ? 1.0f : 0.0f);
  set_vec3(gl, pass.box_min, f.box.min);
  set_vec3(gl, pass.box_max, f.box.max);
  set_vec3(gl, pass.box_centre, f.box.centre);
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, g.cube.texture());
  draw_mesh_with(g.mirror_vbo, sh::kAttrNormal);
}

void Renderer::draw_sphere_mirror(const FrameSetup& f) {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  // The map belongs to this view's rotation: rebuilt on the CPU, uploaded in place.
  const glm::mat3 rotation(f.view);
  const int size = std::max(1, f.frame.sphere_map_size);
  const FrameClock::time_point cpu_start = FrameClock::now();
  build_sphere_map(environment_.faces, rotation, size, sphere_scratch_);
  timings_.cpu_ms = ms_since(cpu_start);
  gl.BindTexture(GL_TEXTURE_2D, g.sphere_texture);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (g.sphere_size != size) {
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, size, size, 0, GL_RGBA, GL_UNSIGNED_BYTE, sphere_scratch_.rgba.data());
    set_environment_sampling(gl, GL_TEXTURE_2D, false, 1);
    g.sphere_size = size;
  } else {
    gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, size, size, GL_RGBA, GL_UNSIGNED_BYTE, sphere_scratch_.rgba.data());
  }
  const SpherePass& pass = g.passes.sphere;
  gl.UseProgram(pass.program);
  set_mat4(gl, pass.view_proj, f.view_proj);
  set_mat4(gl, pass.view, f.view);
  gl.UniformMatrix3fv(pass.view_rotation, 1, GL_FALSE, glm::value_ptr(rotation));
  draw_mesh_with(g.mirror_vbo, sh::kAttrNormal);
}

}  // namespace envmap::gl
