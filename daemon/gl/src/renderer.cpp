#include "gl/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "common/log.h"
#include "geometry/mesh_builtin.h"
#include "geometry/reflection.h"
#include "gl/atlas_image.h"
#include "gl/environment_textures.h"
#include "gl/offscreen_target.h"
#include "gl/shader_program.h"
#include "gl/sphere_map.h"
#include "render_passes.h"
#include "shaders.h"

namespace envmap::gl {

namespace sh = shaders;

// A dynamic buffer that grows geometrically and is otherwise updated in place. Growth stops at
// `max_bytes` (what the frame's limits allow, at least `bytes`): with a software driver the buffer is
// process memory like any other.
struct DynamicBuffer {
  GLuint name = 0;
  GLsizeiptr capacity = 0;
  void upload(const GlApi& gl, GLenum target, const void* data, GLsizeiptr bytes,
              GLsizeiptr max_bytes = std::numeric_limits<GLsizeiptr>::max()) {
    gl.BindBuffer(target, name);
    if (bytes > capacity) {
      capacity = std::max<GLsizeiptr>(bytes, std::min(max_bytes, capacity + capacity / 2));
      gl.BufferData(target, capacity, nullptr, GL_DYNAMIC_DRAW);
    }
    if (bytes > 0) gl.BufferSubData(target, 0, bytes, data);
  }
};

struct Renderer::Gpu {
  OffscreenTarget target;
  AtlasTexture atlas;
  CubeMapTexture cube;
  GLuint sphere_texture = 0;
  int sphere_size = 0;
  RenderPasses passes;  // the programs, with their uniform locations
  GLuint room_vbo = 0, room_ibo = 0;
  GLuint mirror_vbo = 0, mirror_ibo = 0;  // world position + world normal; the mesh's indices
  GLsizei mirror_index_count = 0;
  DynamicBuffer reflection_vbo, uv_vbo, uv_ibo;
  uint64_t uv_uploaded = 0;  // the serial (UvLease) of the buffer uv_vbo and uv_ibo hold; 0: none
  // The glPixelStorei parameter that makes glReadPixels write the top row first, or 0 (none).
  GLenum pack_reverse_rows = 0;
};

namespace {

constexpr GLenum kTextureCubeMapSeamless = 0x884F;    // desktop GL 3.2 / ARB_seamless_cube_map
constexpr GLenum kPackReverseRowOrderAngle = 0x93A4;  // GL_ANGLE_pack_reverse_row_order (GLES)
constexpr GLenum kPackInvertMesa = 0x8758;            // GL_MESA_pack_invert (desktop GL)

// glReadPixels returns the bottom row first and an Image wants the top row first. These extensions
// (one switch inside Mesa) reverse the rows while the pixels are packed, so the readback writes the
// destination once, top first, instead of writing it and then swapping every row pair.
GLenum pack_reverse_rows_parameter(const GlApi& gl) {
  const GLubyte* ext = gl.GetString(GL_EXTENSIONS);
  if (ext == nullptr) return 0;
  const std::string_view list(reinterpret_cast<const char*>(ext));
  if (gl.caps.flavour == GlFlavour::Gles)
    return has_extension_token(list, "GL_ANGLE_pack_reverse_row_order") ? kPackReverseRowOrderAngle : 0;
  return has_extension_token(list, "GL_MESA_pack_invert") ? kPackInvertMesa : 0;
}

void delete_buffer(const GlApi& gl, GLuint& b) {
  if (b != 0) gl.DeleteBuffers(1, &b);
  b = 0;
}

void set_mat4(const GlApi& gl, GLint location, const glm::mat4& m) {
  gl.UniformMatrix4fv(location, 1, GL_FALSE, glm::value_ptr(m));
}
void set_vec3(const GlApi& gl, GLint location, const glm::vec3& v) { gl.Uniform3fv(location, 1, glm::value_ptr(v)); }

// Bytes of `count` elements of `size` each, as a GL size; saturates (a limit of SIZE_MAX is none).
GLsizeiptr bytes_within(size_t count, size_t size) {
  const size_t most = static_cast<size_t>(std::numeric_limits<GLsizeiptr>::max());
  return static_cast<GLsizeiptr>(count > most / size ? most : count * size);
}

// Mesh vertices between cancel polls in cubemap-vertex's reflections (well under a millisecond).
constexpr size_t kVerticesPerPoll = 4096;

// Near and far planes that hold the whole room from this eye.
void clip_planes(const Room& room, glm::vec3 eye, float& near_plane, float& far_plane) {
  const glm::vec3 reach = glm::max(glm::abs(eye - room.min), glm::abs(eye - room.max));
  far_plane = glm::length(reach) * 1.01f + 0.01f;
  near_plane = std::max(1e-3f, far_plane * 1e-4f);
}

}  // namespace

Renderer::Renderer(const RendererOptions& options) : options_(options) {}

Renderer::~Renderer() {
  if (context_ && gpu_ && context_->make_current()) release_gpu();
}

Result<std::unique_ptr<Renderer>> Renderer::create(const RendererOptions& options) {
  if (options.atlas_face_size < 0 || options.atlas_face_size > AtlasLayout::kMaxFaceSize)
    return Error{"renderer: atlas face size " + std::to_string(options.atlas_face_size) + " out of range [0, " +
                 std::to_string(AtlasLayout::kMaxFaceSize) + "]"};
  std::unique_ptr<Renderer> r(new Renderer(options));
  Result<std::unique_ptr<Context>> ctx = create_context(options.context);
  if (!ctx) return ctx.error();
  r->context_ = std::move(ctx.value());
  // A rebuild after a reset must come back on the same backend, not whatever "auto" finds then.
  r->options_.context.backend = std::string(r->context_->backend_name());
  if (!r->context_->gl().caps.uint_indices)
    return Error{r->context_->describe() + ": 32-bit indices (GL_OES_element_index_uint) are required"};
  if (Status s = r->build_gpu(); !s) return s.error();
  return r;
}

Status Renderer::build_gpu() {
  const GlApi& gl = context_->gl();
  gpu_ = std::make_unique<Gpu>();
  Gpu& g = *gpu_;
  if (Status s = g.passes.link(gl); !s) {
    log(LogLevel::Error, s.error().message);
    return s;
  }
  gl.GenBuffers(1, &g.room_vbo);
  gl.GenBuffers(1, &g.room_ibo);
  gl.GenBuffers(1, &g.mirror_vbo);
  gl.GenBuffers(1, &g.mirror_ibo);
  gl.GenBuffers(1, &g.reflection_vbo.name);
  gl.GenBuffers(1, &g.uv_vbo.name);
  gl.GenBuffers(1, &g.uv_ibo.name);
  gl.GenTextures(1, &g.sphere_texture);
  if (gl.caps.seamless_cube_enable) gl.Enable(kTextureCubeMapSeamless);
  g.pack_reverse_rows = pack_reverse_rows_parameter(gl);
  if (Status s = check_gl(gl, "creating renderer objects"); !s) return s;
  if (has_environment_)
    if (Status s = upload_environment(); !s) return s;
  if (has_mirror_)
    if (Status s = upload_mirror(); !s) return s;
  return ok_status();
}

void Renderer::release_gpu() {
  if (!gpu_) return;
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  g.target.release(gl);
  g.atlas.release(gl);
  g.cube.release(gl);
  if (g.sphere_texture != 0) gl.DeleteTextures(1, &g.sphere_texture);
  g.passes.release(gl);
  for (GLuint* b :
       {&g.room_vbo, &g.room_ibo, &g.mirror_vbo, &g.mirror_ibo, &g.reflection_vbo.name, &g.uv_vbo.name, &g.uv_ibo.name})
    delete_buffer(gl, *b);
  gpu_.reset();
}

Status Renderer::set_environment(const Environment& environment) {
  if (Status s = validate_cube_faces(environment.faces); !s) return s;
  if (Status s = validate_room(environment.room); !s) return s;
  environment_ = environment;
  const int size = options_.atlas_face_size;
  if (size > 0 && environment_.faces[0].width != size)
    for (Image& face : environment_.faces) face = resample_bilinear(face, size, size);
  has_environment_ = true;
  if (Status s = context_->make_current(); !s) return s;
  return upload_environment();
}

Status Renderer::update_environment_faces(const CubeFaces& faces, FaceMask changed) {
  if (!has_environment_) return Error{"update_environment_faces needs an environment first (set_environment)"};
  if (Status s = validate_cube_faces(faces); !s) return s;
  if (changed.none()) return ok_status();
  const int size = options_.atlas_face_size;
  // Without a configured face size the faces' own is the atlas's: a new one moves every texel.
  if (size == 0 && faces[0].width != environment_.faces[0].width) return set_environment({faces, environment_.room});
  for (size_t f = 0; f < 6; ++f) {
    if (!changed.test(f)) continue;
    // Per face, as set_environment resamples: the unchanged faces' copies are already at this size.
    environment_.faces[f] = size > 0 && faces[f].width != size ? resample_bilinear(faces[f], size, size) : faces[f];
  }
  if (Status s = context_->make_current(); !s) return s;
  return upload_environment_faces(changed);
}

Status Renderer::upload_environment_faces(FaceMask changed) {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  Status updated = g.atlas.update_faces(gl, environment_.faces, changed);
  if (updated) updated = g.cube.update_faces(gl, environment_.faces, changed);
  if (!updated) {
    // The textures may hold part of the update; a whole upload from the CPU copies puts them right.
    log(LogLevel::Warning,
        "environment face update failed (" + updated.error().message + "); uploading the whole environment");
    return upload_environment();
  }
  environment_face_uploads_ += changed.count();
  return ok_status();
}

AtlasLayout atlas_layout_for(const RendererOptions& options, int face_size) {
  const int gutter = std::min(options.atlas_gutter, face_size);
  return AtlasLayout{.face_size = face_size,
                     .gutter = options.mipmaps ? mipmapped_gutter(face_size, gutter) : gutter,
                     .arrangement = options.atlas_arrangement};
}

Status Renderer::upload_environment() {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  const AtlasLayout layout = atlas_layout_for(options_, environment_.faces[0].width);
  if (Status s = g.atlas.upload(gl, environment_.faces, layout, options_.mipmaps); !s) return s;
  if (Status s = g.cube.upload(gl, environment_.faces, options_.mipmaps); !s) return s;

  // The room box: 8 corners, 12 triangles seen from inside (culling stays off, so winding is moot).
  const Room& room = environment_.room;
  float corners[24];
  for (int i = 0; i < 8; ++i) {
    corners[i * 3 + 0] = (i & 1) ? room.max.x : room.min.x;
    corners[i * 3 + 1] = (i & 2) ? room.max.y : room.min.y;
    corners[i * 3 + 2] = (i & 4) ? room.max.z : room.min.z;
  }
  static constexpr GLushort kBoxIndices[36] = {0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3,   // -x, +x
                                               0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6,   // -y, +y
                                               0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5};  // -z, +z
  gl.BindBuffer(GL_ARRAY_BUFFER, g.room_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.room_ibo);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof kBoxIndices, kBoxIndices, GL_STATIC_DRAW);
  if (Status s = check_gl(gl, "uploading the environment"); !s) return s;
  ++environment_full_uploads_;
  environment_face_uploads_ += kCubeFaceCount;
  return ok_status();
}

Status Renderer::set_mirror(const Mesh& mesh, const ObjectTransform& transform,
                            std::shared_ptr<const MeshClusters> clusters) {
  if (clusters && clusters->matches(mesh)) {
    clusters_ = std::move(clusters);  // built from a mesh that validated
  } else {
    Result<MeshClusters> built = MeshClusters::build(mesh);  // validates the mesh first
    if (!built) return built.error();
    clusters_ = std::make_shared<const MeshClusters>(std::move(built).value());
  }
  mesh_ = mesh;
  transform_ = transform;
  has_mirror_ = true;
  ++mirror_version_;
  if (Status s = context_->make_current(); !s) return s;
  return upload_mirror();
}

Status Renderer::upload_mirror() {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  // World-space positions and unit normals, once: the per-pixel modes transform nothing per frame.
  std::vector<float> data(mesh_.vertex_count() * 6);
  const glm::mat4& model = transform_.model();
  const glm::mat3& nm = transform_.normal_matrix();
  for (size_t i = 0; i < mesh_.vertex_count(); ++i) {
    const glm::vec3 p = glm::vec3(model * glm::vec4(mesh_.positions[i], 1.0f));
    const glm::vec3 n = glm::normalize(nm * mesh_.normals[i]);
    std::copy_n(glm::value_ptr(p), 3, &data[i * 6]);
    std::copy_n(glm::value_ptr(n), 3, &data[i * 6 + 3]);
  }
  gl.BindBuffer(GL_ARRAY_BUFFER, g.mirror_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.mirror_ibo);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh_.indices.size() * sizeof(uint32_t)),
                mesh_.indices.data(), GL_STATIC_DRAW);
  g.mirror_index_count = static_cast<GLsizei>(mesh_.indices.size());
  vertex_scratch_.reserve(mesh_.vertex_count() * 6);
  return check_gl(gl, "uploading the mirror");
}

bool Renderer::context_lost() {
  if (simulated_loss_) {
    simulated_loss_ = false;
    return true;
  }
  const GlApi& gl = context_->gl();
  return context_->robust() && gl.GetGraphicsResetStatus && gl.GetGraphicsResetStatus() != GL_NO_ERROR;
}

Status Renderer::rebuild_after_loss() {
  log(LogLevel::Warning, context_->describe() + ": context lost; rebuilding the context and its textures and buffers");
  // The old names died with the context: forget them rather than delete them on a dead context.
  gpu_.reset();
  context_.reset();
  Result<std::unique_ptr<Context>> ctx = create_context(options_.context);
  if (!ctx) return Error{"rebuilding after a context loss: " + ctx.error().message};
  context_ = std::move(ctx.value());
  ++rebuilds_;
  return build_gpu();
}

Status Renderer::render(const Pose& pose, const FrameOptions& frame, Image& out) {
  // Validated before the Image is sized by it.
  if (Status s = validate_pose(pose); !s) return s;
  if (out.width != pose.width || out.height != pose.height) out = Image(pose.width, pose.height);
  return render_into(pose, frame, out.rgba);
}

Status Renderer::render_into(const Pose& pose, const FrameOptions& frame, std::span<uint8_t> rgba) {
  if (frame.mode == RenderMode::Raytrace) return Error{"raytrace is the CPU reference: render it with raytracer.h"};
  if (!has_environment_ || !has_mirror_) return Error{"render needs an environment and a mirror first"};
  if (Status s = validate_pose(pose); !s) return s;
  if (rgba.size() != static_cast<size_t>(pose.width) * static_cast<size_t>(pose.height) * 4)
    return Error{"render_into: the destination holds " + std::to_string(rgba.size()) + " bytes, a " +
                 std::to_string(pose.width) + "x" + std::to_string(pose.height) + " RGBA frame needs " +
                 std::to_string(static_cast<size_t>(pose.width) * static_cast<size_t>(pose.height) * 4)};
  if (frame.box_projection && !mode_supports_box_projection(frame.mode))
    return Error{"box projection does not apply to mode " + std::string(mode_name(frame.mode))};
  if (frame.mipmapped && !options_.mipmaps)
    return Error{"a mipmapped frame needs a renderer created with mipmaps (its mip chains are not built)",
                 ErrorKind::InvalidInput};
  if (Status s = context_->make_current(); !s) return s;
  // A reset between frames, then one during this frame: each rebuilds once and draws again.
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (context_lost()) {
      if (Status s = rebuild_after_loss(); !s) return s;
    }
    Status drawn = draw_frame(pose, frame, rgba);
    if (!context_lost()) return drawn;
    if (Status s = rebuild_after_loss(); !s) return s;
  }
  return draw_frame(pose, frame, rgba);
}

namespace {
using FrameClock = std::chrono::steady_clock;
double ms_since(FrameClock::time_point t) {
  return std::chrono::duration<double, std::milli>(FrameClock::now() - t).count();
}
}  // namespace

Status Renderer::draw_frame(const Pose& pose, const FrameOptions& frame, std::span<uint8_t> rgba) {
  const FrameClock::time_point frame_start = FrameClock::now();
  timings_ = {};
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  Result<Camera> camera = Camera::from_pose(pose);
  if (!camera) return camera.error();
  if (!g.target.valid() || g.target.width() != pose.width || g.target.height() != pose.height)
    if (Status s = g.target.create(gl, pose.width, pose.height); !s) return s;

  float near_plane = 0.0f, far_plane = 0.0f;
  clip_planes(environment_.room, pose.eye, near_plane, far_plane);
  const glm::mat4 view = camera->view_matrix();
  const glm::mat4 view_proj = camera->projection_matrix(near_plane, far_plane) * view;
  const Room& room = environment_.room;
  const BoxProjection box{room.min, room.max, room.capture_centre};
  const bool use_box = frame.box_projection;

  g.target.bind(gl);
  gl.Disable(GL_CULL_FACE);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.DepthMask(GL_TRUE);
  gl.ClearColor(0.0f, 0.0f, 0.0f, 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  for (GLuint a = 0; a <= sh::kAttrReflection; ++a) gl.DisableVertexAttribArray(a);
  gl.ActiveTexture(GL_TEXTURE0);
  // The frame's filter, on both environment textures (the background may draw from either).
  if (Status s = g.atlas.set_trilinear(gl, frame.mipmapped); !s) return s;
  if (Status s = g.cube.set_trilinear(gl, frame.mipmapped); !s) return s;

  const bool atlas_family = frame.mode == RenderMode::Atlas || frame.mode == RenderMode::AtlasProj;
  const AtlasLayout& layout = g.atlas.layout();

  // The background: the room's walls, from the atlas (atlas modes: plain 2D texturing throughout) or
  // the cube map (the others).
  {
    const BackgroundPass& bg = atlas_family ? g.passes.background_atlas : g.passes.background_cube;
    gl.UseProgram(bg.program);
    set_mat4(gl, bg.view_proj, view_proj);
    set_vec3(gl, bg.capture_centre, room.capture_centre);
    if (atlas_family) {
      gl.BindTexture(GL_TEXTURE_2D, g.atlas.texture());
      for (CubeFace f : kAllCubeFaces) {
        const glm::vec2 o = layout.atlas_uv(f, glm::vec2(0.0f));
        gl.Uniform2fv(bg.face_origin[static_cast<size_t>(face_index(f))], 1, glm::value_ptr(o));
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

  auto attrib = [&](GLuint location, GLint size, GLsizei stride, size_t offset) {
    gl.VertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(offset));
    gl.EnableVertexAttribArray(location);
  };
  // The mirror's triangles, from a buffer that interleaves each vertex's position with one more
  // vec3 (its normal or its reflection: 24 bytes a vertex).
  auto draw_mirror = [&](GLuint vbo, GLuint second_attribute) {
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    attrib(sh::kAttrPosition, 3, 24, 0);
    attrib(second_attribute, 3, 24, 12);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.mirror_ibo);
    gl.DrawElements(GL_TRIANGLES, g.mirror_index_count, GL_UNSIGNED_INT, nullptr);
  };

  switch (frame.mode) {
    case RenderMode::Atlas:
    case RenderMode::AtlasProj: {
      Result<UvLease> uvs = frame_uv_buffer(pose, frame);
      if (!uvs) return uvs.error();
      drawn_uv_ = std::move(uvs.value());
      const UvBuffer& uv_buffer = drawn_uv_.buffer();
      const AtlasPass& pass = frame.mode == RenderMode::Atlas ? g.passes.atlas_affine : g.passes.atlas_projective;
      gl.UseProgram(pass.program);
      set_mat4(gl, pass.view_proj, view_proj);
      gl.BindTexture(GL_TEXTURE_2D, g.atlas.texture());
      if (g.uv_uploaded != drawn_uv_.serial()) {  // a reused buffer is on the GPU already
        const UvLimits& limits = frame.uv_limits;
        g.uv_vbo.upload(gl, GL_ARRAY_BUFFER, uv_buffer.vertices.data(),
                        static_cast<GLsizeiptr>(uv_buffer.vertices.size() * sizeof(UvVertex)),
                        bytes_within(limits.max_vertices, sizeof(UvVertex)));
        g.uv_ibo.upload(gl, GL_ELEMENT_ARRAY_BUFFER, uv_buffer.indices.data(),
                        static_cast<GLsizeiptr>(uv_buffer.indices.size() * sizeof(uint32_t)),
                        bytes_within(limits.max_indices, sizeof(uint32_t)));
        g.uv_uploaded = drawn_uv_.serial();
      }
      gl.BindBuffer(GL_ARRAY_BUFFER, g.uv_vbo.name);
      attrib(sh::kAttrPosition, 3, sizeof(UvVertex), offsetof(UvVertex, position));
      attrib(sh::kAttrUv, 2, sizeof(UvVertex), offsetof(UvVertex, uv));
      attrib(sh::kAttrUvq, 3, sizeof(UvVertex), offsetof(UvVertex, uvq));
      gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.uv_ibo.name);
      gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(uv_buffer.indices.size()), GL_UNSIGNED_INT, nullptr);
      break;
    }
    case RenderMode::CubemapVertex: {
      // World positions and per-vertex reflections (reflection.h), recomputed for this eye.
      const glm::mat4& model = transform_.model();
      const glm::mat3& nm = transform_.normal_matrix();
      const FrameClock::time_point cpu_start = FrameClock::now();
      const size_t nv = mesh_.vertex_count();
      const UvLimits& limits = frame.uv_limits;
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
          if (!lookup_direction(x, n, pose.eye, use_box ? &box : nullptr, r)) r = n;
          std::copy_n(glm::value_ptr(x), 3, &vertex_scratch_[i * 6]);
          std::copy_n(glm::value_ptr(r), 3, &vertex_scratch_[i * 6 + 3]);
        }
      }
      timings_.cpu_ms = ms_since(cpu_start);
      g.reflection_vbo.upload(gl, GL_ARRAY_BUFFER, vertex_scratch_.data(),
                              static_cast<GLsizeiptr>(vertex_scratch_.size() * sizeof(float)));
      gl.UseProgram(g.passes.cube_vertex.program);
      set_mat4(gl, g.passes.cube_vertex.view_proj, view_proj);
      gl.BindTexture(GL_TEXTURE_CUBE_MAP, g.cube.texture());
      draw_mirror(g.reflection_vbo.name, sh::kAttrReflection);
      break;
    }
    case RenderMode::CubemapPixel: {
      const CubePixelPass& pass = g.passes.cube_pixel;
      gl.UseProgram(pass.program);
      set_mat4(gl, pass.view_proj, view_proj);
      set_vec3(gl, pass.eye, pose.eye);
      gl.Uniform1f(pass.box_enabled, use_box ? 1.0f : 0.0f);
      set_vec3(gl, pass.box_min, box.min);
      set_vec3(gl, pass.box_max, box.max);
      set_vec3(gl, pass.box_centre, box.centre);
      gl.BindTexture(GL_TEXTURE_CUBE_MAP, g.cube.texture());
      draw_mirror(g.mirror_vbo, sh::kAttrNormal);
      break;
    }
    case RenderMode::Spheremap: {
      // The map belongs to this view's rotation: rebuilt on the CPU, uploaded in place.
      const glm::mat3 rotation(view);
      const int size = std::max(1, frame.sphere_map_size);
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
      set_mat4(gl, pass.view_proj, view_proj);
      set_mat4(gl, pass.view, view);
      gl.UniformMatrix3fv(pass.view_rotation, 1, GL_FALSE, glm::value_ptr(rotation));
      draw_mirror(g.mirror_vbo, sh::kAttrNormal);
      break;
    }
    case RenderMode::Raytrace: break;  // refused in render()
  }
  if (Status s = check_gl(gl, std::string("drawing ") + std::string(mode_name(frame.mode))); !s) return s;
  // glReadPixels waits for the draw anyway; finishing first separates the two in timings_.
  gl.Finish();
  timings_.draw_ms = std::max(0.0, ms_since(frame_start) - timings_.cpu_ms);
  const FrameClock::time_point read_start = FrameClock::now();
  Status read = read_top_first(rgba);
  timings_.readback_ms = ms_since(read_start);
  return read;
}

FrameUvOptions frame_uv_options(const Pose& pose, const FrameOptions& frame, const AtlasLayout& layout,
                                const Room& room) {
  FrameUvOptions out;
  out.options = frame.uv;
  out.options.layout = layout;
  out.options.box_projection =
      frame.box_projection ? std::optional<BoxProjection>(BoxProjection{room.min, room.max, room.capture_centre})
                           : std::nullopt;
  out.options.view_culling.reset();
  if (frame.frustum_culling) {
    out.view = view_pyramid(pose, 0.0f);
    // Culled to a pyramid wider than this view, so that the buffer outlives small turns.
    out.options.view_culling = view_pyramid(pose, std::max(frame.frustum_margin_deg, 0.0f));
  }
  return out;
}

AtlasLayout Renderer::atlas_layout() const { return gpu_ ? gpu_->atlas.layout() : AtlasLayout{}; }

const UvBuffer& Renderer::uv_buffer() const {
  static const UvBuffer kNone;
  return drawn_uv_ ? drawn_uv_.buffer() : kNone;
}

Result<UvLease> Renderer::frame_uv_buffer(const Pose& pose, const FrameOptions& frame) {
  const FrameUvOptions wanted = frame_uv_options(pose, frame, gpu_->atlas.layout(), environment_.room);
  if (const UvLease* brought = frame.uv_buffer; brought && *brought) {
    const UvOptions& made = brought->options();
    if (made.layout == wanted.options.layout && made.box_projection == wanted.options.box_projection) return *brought;
  }
  // Drop the hold on the last buffer first: its storage then serves this one.
  drawn_uv_.reset();
  if (!own_uvs_) own_uvs_.emplace(options_.uv_threads, 1);
  UvRequest request{.mesh = mesh_,
                    .clusters = clusters_.get(),
                    .mirror_id = mirror_version_,
                    .transform = transform_,
                    .eye = pose.eye,
                    .options = wanted.options,
                    .view = wanted.view,
                    .limits = frame.uv_limits};
  Result<UvProvider::Provided> provided = own_uvs_->provide(request);
  if (!provided) return provided.error();
  timings_.uv_reused = provided->reused;
  timings_.cpu_ms = provided->generate_ms;
  return std::move(provided->lease);
}

Status Renderer::read_top_first(std::span<uint8_t> rgba) {
  const GlApi& gl = context_->gl();
  const Gpu& g = *gpu_;
  const int width = g.target.width();
  const int height = g.target.height();
  gl.BindFramebuffer(GL_FRAMEBUFFER, g.target.framebuffer());
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  if (g.pack_reverse_rows != 0) {
    gl.PixelStorei(g.pack_reverse_rows, GL_TRUE);
    gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    // Back to GL's default: other readers on this context (room capture) want GL's row order.
    gl.PixelStorei(g.pack_reverse_rows, GL_FALSE);
    return check_gl(gl, "glReadPixels (rows reversed)");
  }
  gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  if (Status s = check_gl(gl, "glReadPixels"); !s) return s;
  // No reversing readback: swap the rows in place (no scratch allocation).
  const size_t row = static_cast<size_t>(width) * 4;
  for (int y = 0; y < height / 2; ++y) {
    uint8_t* a = rgba.data() + static_cast<size_t>(y) * row;
    uint8_t* b = rgba.data() + static_cast<size_t>(height - 1 - y) * row;
    std::swap_ranges(a, a + row, b);
  }
  return ok_status();
}

Result<MirrorGeometry> mirror_geometry(const MirrorObject& mirror, size_t sphere_triangles) {
  if (const auto* sphere = std::get_if<MirrorSphere>(&mirror)) {
    Result<Mesh> mesh = make_uv_sphere_with_triangles(sphere_triangles, 1.0f);
    if (!mesh) return mesh.error();
    const glm::mat4 model = glm::scale(glm::translate(glm::mat4(1.0f), sphere->centre), glm::vec3(sphere->radius));
    Result<ObjectTransform> t = ObjectTransform::from_model(model);
    if (!t) return t.error();
    return MirrorGeometry{std::move(mesh.value()), t.value()};
  }
  const auto& m = std::get<MirrorMesh>(mirror);
  return MirrorGeometry{m.mesh, m.transform};
}

}  // namespace envmap::gl
