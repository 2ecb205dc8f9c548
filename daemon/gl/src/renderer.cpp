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
#include "render_passes.h"
#include "renderer_gpu.h"
#include "shaders.h"

namespace envmap::gl {

namespace sh = shaders;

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

// The bytes of a pose's RGBA frame.
size_t rgba_bytes(const Pose& pose) { return static_cast<size_t>(pose.width) * static_cast<size_t>(pose.height) * 4; }

// A software rasteriser's draws of a large mesh leave the driver's memory grown until the context
// goes (llvmpipe, a 0.5 M-triangle frame: about 60 MiB of live driver allocations, most of them
// blocks of 64 KiB): a mirror of at least this many triangles, followed by one of at most a quarter
// of it, has its context recreated, so that the process gives that memory back.
constexpr size_t kDriverMemoryTriangles = size_t{1} << 17;

// Software rasterisers draw on the CPU, into memory the readback copies from: there is no transfer
// to overlap, and a pixel buffer adds a copy (envmap-bench --readback).
bool software_rasteriser(const GlCaps& caps) {
  for (std::string_view name : {"llvmpipe", "softpipe", "swrast", "SwiftShader"})
    if (caps.renderer.find(name) != std::string::npos) return true;
  return false;
}

Result<bool> resolve_deferred_readback(ReadbackMode mode, const GlCaps& caps) {
  switch (mode) {
    case ReadbackMode::Direct: return false;
    case ReadbackMode::Auto: return caps.pixel_buffer_readback && !software_rasteriser(caps);
    case ReadbackMode::PixelBuffer:
      if (!caps.pixel_buffer_readback)
        return Error{
            "pixel-buffer readback needs GLES 3.0 or desktop GL 3.2 (glMapBufferRange, glFenceSync); this "
            "context is " +
            caps.version};
      return true;
  }
  return false;
}

// Near and far planes that hold the whole room from this eye.
void clip_planes(const Room& room, glm::vec3 eye, float& near_plane, float& far_plane) {
  const glm::vec3 reach = glm::max(glm::abs(eye - room.min), glm::abs(eye - room.max));
  far_plane = glm::length(reach) * 1.01f + 0.01f;
  near_plane = std::max(1e-3f, far_plane * 1e-4f);
}

}  // namespace

std::string_view readback_mode_name(ReadbackMode mode) {
  switch (mode) {
    case ReadbackMode::Auto: return "auto";
    case ReadbackMode::Direct: return "direct";
    case ReadbackMode::PixelBuffer: return "pixel-buffer";
  }
  return "?";
}

std::optional<ReadbackMode> parse_readback_mode(std::string_view name) {
  for (ReadbackMode m : kReadbackModes)
    if (name == readback_mode_name(m)) return m;
  return std::nullopt;
}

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
  gl.GenBuffers(1, &g.resolve_vbo);
  // One triangle whose clip-space corners (-1, -1), (3, -1), (-1, 3) cover the viewport.
  static constexpr float kCoveringTriangle[9] = {-1.0f, -1.0f, 0.0f, 3.0f, -1.0f, 0.0f, -1.0f, 3.0f, 0.0f};
  gl.BindBuffer(GL_ARRAY_BUFFER, g.resolve_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof kCoveringTriangle, kCoveringTriangle, GL_STATIC_DRAW);
  gl.GenTextures(1, &g.sphere_texture);
  if (gl.caps.seamless_cube_enable) gl.Enable(kTextureCubeMapSeamless);
  g.pack_reverse_rows = pack_reverse_rows_parameter(gl);
  Result<bool> deferred = resolve_deferred_readback(options_.readback, gl.caps);
  if (!deferred) return deferred.error();
  deferred_readback_ = deferred.value();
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
  g.supersampled.release(gl);
  g.atlas.release(gl);
  g.cube.release(gl);
  if (g.sphere_texture != 0) gl.DeleteTextures(1, &g.sphere_texture);
  g.passes.release(gl);
  g.readback.destroy(gl);
  for (GLuint* b : {&g.room_vbo, &g.room_ibo, &g.mirror_vbo, &g.mirror_ibo, &g.reflection_vbo.name, &g.uv_vbo.name,
                    &g.uv_ibo.name, &g.resolve_vbo})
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
  const size_t old_triangles = has_mirror_ ? mesh_.triangle_count() : 0;
  // A fresh copy: assigning into mesh_ would keep the old mesh's capacity.
  mesh_ = Mesh(mesh);
  transform_ = transform;
  has_mirror_ = true;
  ++mirror_version_;
  if (Status s = context_->make_current(); !s) return s;
  release_mirror_storage();
  if (software_rasteriser(context_->gl().caps) && started_.empty() && old_triangles >= kDriverMemoryTriangles &&
      mesh_.triangle_count() * 4 <= old_triangles)
    return recreate_context();  // uploads the new mirror from mesh_
  return upload_mirror();
}

Status Renderer::recreate_context() {
  // The new context first: where none can be had, the old one goes on (its memory kept).
  Result<std::unique_ptr<Context>> ctx = create_context(options_.context);
  if (!ctx) {
    log(LogLevel::Warning,
        "a new context to free the last mirror's driver memory: " + ctx.error().message + "; the old context is kept");
    if (Status s = context_->make_current(); !s) return s;
    return upload_mirror();
  }
  // The old context's objects are deleted on it, then it goes.
  if (Status s = context_->make_current(); !s) return s;
  release_gpu();
  context_ = std::move(ctx.value());
  if (Status s = context_->make_current(); !s) return s;
  return build_gpu();
}

void Renderer::release_mirror_storage() {
  // Nothing made for the old mirror can be drawn again (own_uvs_'s entries are keyed by
  // mirror_version_): its UV buffer, the provider's cache and scratch, the reflections' scratch and
  // the dynamic GL buffers go back, so that a large mirror's memory leaves with it. Every frame of
  // the new mirror uploads its buffers whole, so its pixels are the same either way.
  drawn_uv_.reset();
  if (own_uvs_) own_uvs_->release_memory();
  std::vector<float>().swap(vertex_scratch_);
  if (!gpu_) return;
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  g.uv_uploaded = 0;
  g.uv_vbo.release_storage(gl, GL_ARRAY_BUFFER);
  g.uv_ibo.release_storage(gl, GL_ELEMENT_ARRAY_BUFFER);
  g.reflection_vbo.release_storage(gl, GL_ARRAY_BUFFER);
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

Status Renderer::check_frame(const Pose& pose, const FrameOptions& frame, size_t destination_bytes) const {
  if (frame.mode == RenderMode::Raytrace) return Error{"raytrace is the CPU reference: render it with raytracer.h"};
  if (!has_environment_ || !has_mirror_) return Error{"render needs an environment and a mirror first"};
  if (Status s = validate_pose(pose); !s) return s;
  const size_t wanted = rgba_bytes(pose);
  if (destination_bytes != wanted)
    return Error{"render_into: the destination holds " + std::to_string(destination_bytes) + " bytes, a " +
                 std::to_string(pose.width) + "x" + std::to_string(pose.height) + " RGBA frame needs " +
                 std::to_string(wanted)};
  if (frame.box_projection && !mode_supports_box_projection(frame.mode))
    return Error{"box projection does not apply to mode " + std::string(mode_name(frame.mode))};
  if (frame.samples_per_axis < 1 || frame.samples_per_axis > kMaxFrameSamplesPerAxis)
    return Error{"samples_per_axis must be in [1, " + std::to_string(kMaxFrameSamplesPerAxis) + "], got " +
                     std::to_string(frame.samples_per_axis),
                 ErrorKind::InvalidInput};
  if (frame.mipmapped && !options_.mipmaps)
    return Error{"a mipmapped frame needs a renderer created with mipmaps (its mip chains are not built)",
                 ErrorKind::InvalidInput};
  return ok_status();
}

template <class Attempt>
Status Renderer::with_rebuilds(Attempt attempt) {
  if (Status s = context_->make_current(); !s) return s;
  for (int tries = 0; tries < 2; ++tries) {
    if (context_lost()) {
      if (Status s = rebuild_after_loss(); !s) return s;
    }
    Status done = attempt();
    if (!context_lost()) return done;
    if (Status s = rebuild_after_loss(); !s) return s;
  }
  return attempt();
}

Status Renderer::render_into(const Pose& pose, const FrameOptions& frame, std::span<uint8_t> rgba) {
  if (Status s = check_frame(pose, frame, rgba.size()); !s) return s;
  if (deferred_readback_) {
    Result<FrameTicket> started = start_frame(pose, frame);
    if (!started) return started.error();
    return finish_frame(started.value(), rgba);
  }
  return with_rebuilds([&] { return draw_and_read(pose, frame, rgba); });
}

Status Renderer::draw_and_read(const Pose& pose, const FrameOptions& frame, std::span<uint8_t> rgba) {
  if (Status s = draw_frame(pose, frame); !s) return s;
  // glReadPixels waits for the draw anyway; finishing first separates the two in timings_.
  context_->gl().Finish();
  timings_.draw_ms = std::max(0.0, ms_since(timings_start_) - timings_.cpu_ms);
  const FrameClock::time_point read_start = FrameClock::now();
  Status read = read_top_first(rgba);
  timings_.readback_ms = ms_since(read_start);
  return read;
}

Result<Renderer::FrameTicket> Renderer::start_frame(const Pose& pose, const FrameOptions& frame) {
  if (!deferred_readback_) return Error{"start_frame needs pixel-buffer readback (RendererOptions::readback)"};
  if (Status s = check_frame(pose, frame, rgba_bytes(pose)); !s) return s.error();
  size_t slot = 0;
  Status started = with_rebuilds([&] {
    if (Status s = draw_frame(pose, frame); !s) return s;
    timings_.draw_ms = std::max(0.0, ms_since(timings_start_) - timings_.cpu_ms);
    const FrameClock::time_point read_start = FrameClock::now();
    const GlApi& gl = context_->gl();
    gl.BindFramebuffer(GL_FRAMEBUFFER, gpu_->target.framebuffer());
    Result<size_t> taken = gpu_->readback.start(gl, pose.width, pose.height);
    timings_.readback_ms = ms_since(read_start);
    if (!taken) return Status(taken.error());
    slot = taken.value();
    return ok_status();
  });
  if (!started) return started.error();
  StartedFrame f{
      .id = ++last_ticket_, .slot = slot, .rebuild = rebuilds_, .pose = pose, .frame = frame, .timings = timings_};
  // What a redraw after a loss may not point at: the caller's buffer and cancel token are gone by then.
  f.frame.uv_buffer = nullptr;
  f.frame.uv_limits.cancel = nullptr;
  started_.push_back(f);
  return FrameTicket{f.id};
}

Status Renderer::finish_frame(FrameTicket ticket, std::span<uint8_t> rgba) {
  auto it = std::find_if(started_.begin(), started_.end(), [&](const StartedFrame& f) { return f.id == ticket.id; });
  if (it == started_.end()) return Error{"finish_frame: no frame in readback has ticket " + std::to_string(ticket.id)};
  StartedFrame f = *it;
  started_.erase(it);
  if (Status s = context_->make_current(); !s) return s;
  if (rgba.size() != rgba_bytes(f.pose)) {
    if (f.rebuild == rebuilds_) gpu_->readback.release(context_->gl(), f.slot);
    return check_frame(f.pose, f.frame, rgba.size());
  }
  if (f.rebuild == rebuilds_) {
    const FrameClock::time_point read_start = FrameClock::now();
    Status read = gpu_->readback.finish(context_->gl(), f.slot, rgba);
    f.timings.readback_ms += ms_since(read_start);
    const bool lost = context_lost();
    if (!lost) {
      timings_ = f.timings;
      return read;
    }
    if (Status s = rebuild_after_loss(); !s) return s;
  }
  // The context was lost with the frame in its pixel buffer: draw it again and read it back now.
  log(LogLevel::Warning, "a frame in readback was lost with the context; drawing it again");
  return with_rebuilds([&] { return draw_and_read(f.pose, f.frame, rgba); });
}

void Renderer::drop_frame(FrameTicket ticket) {
  auto it = std::find_if(started_.begin(), started_.end(), [&](const StartedFrame& f) { return f.id == ticket.id; });
  if (it == started_.end()) return;
  if (it->rebuild == rebuilds_ && gpu_ && context_->make_current()) gpu_->readback.release(context_->gl(), it->slot);
  started_.erase(it);
}

uint64_t Renderer::readback_bytes() const { return gpu_ ? gpu_->readback.bytes() : 0; }

namespace {
uint64_t target_storage(const OffscreenTarget& t) {
  return t.valid() ? uint64_t{8} * static_cast<uint64_t>(t.width()) * static_cast<uint64_t>(t.height()) : 0;
}
}  // namespace

uint64_t Renderer::target_bytes() const {
  return gpu_ ? target_storage(gpu_->target) + target_storage(gpu_->supersampled) : 0;
}

uint64_t Renderer::supersampled_target_bytes() const { return gpu_ ? target_storage(gpu_->supersampled) : 0; }

void Renderer::release_supersampled_target() {
  if (!gpu_ || !gpu_->supersampled.valid() || !context_->make_current()) return;
  gpu_->supersampled.release(context_->gl());
}

Status Renderer::bind_supersampled_target(const Pose& pose, int n) {
  const GlApi& gl = context_->gl();
  OffscreenTarget& t = gpu_->supersampled;
  const int width = pose.width * n;
  const int height = pose.height * n;
  if (!t.valid() || t.width() != width || t.height() != height)
    if (Status s = t.create(gl, width, height); !s) return s;
  t.bind(gl);
  return ok_status();
}

void Renderer::resolve_supersampled(int n) {
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  const ResolvePass& pass = g.passes.resolve[static_cast<size_t>(n - 2)];
  g.target.bind(gl);
  gl.Disable(GL_DEPTH_TEST);
  gl.DepthMask(GL_FALSE);
  gl.UseProgram(pass.program);
  const glm::vec2 texel(1.0f / static_cast<float>(g.supersampled.width()),
                        1.0f / static_cast<float>(g.supersampled.height()));
  gl.Uniform2fv(pass.texel, 1, glm::value_ptr(texel));
  gl.BindTexture(GL_TEXTURE_2D, g.supersampled.colour_texture());
  for (GLuint a = 0; a <= sh::kAttrReflection; ++a) gl.DisableVertexAttribArray(a);
  gl.BindBuffer(GL_ARRAY_BUFFER, g.resolve_vbo);
  gl.VertexAttribPointer(sh::kAttrPosition, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  gl.EnableVertexAttribArray(sh::kAttrPosition);
  gl.DrawArrays(GL_TRIANGLES, 0, 3);
  gl.DisableVertexAttribArray(sh::kAttrPosition);
  gl.DepthMask(GL_TRUE);
}

Status Renderer::draw_frame(const Pose& pose, const FrameOptions& frame) {
  timings_start_ = FrameClock::now();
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

  const int n = frame.samples_per_axis;
  if (n > 1) {
    if (Status s = bind_supersampled_target(pose, n); !s) return s;
  } else {
    g.target.bind(gl);
  }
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

  const FrameSetup setup{
      .pose = pose, .frame = frame, .view = view, .view_proj = view_proj, .box = box, .use_box = frame.box_projection};
  draw_background(setup);
  if (Status s = draw_mirror(setup); !s) return s;
  if (n > 1) resolve_supersampled(n);
  return check_gl(gl, std::string("drawing ") + std::string(mode_name(frame.mode)));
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
