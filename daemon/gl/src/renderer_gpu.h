// The GL objects a Renderer owns (renderer.cpp builds and releases them; the per-mode draws,
// mirror_passes.cpp, use them), what a frame's passes share, and the small helpers both files use.
// Private to the gl module.
#pragma once

#include <chrono>
#include <cstddef>
#include <limits>

#include <glm/gtc/type_ptr.hpp>
#include <glm/mat4x4.hpp>

#include "geometry/reflection.h"
#include "geometry/scene.h"
#include "gl/environment_textures.h"
#include "gl/gl_api.h"
#include "gl/offscreen_target.h"
#include "gl/renderer.h"
#include "pixel_readback.h"
#include "render_passes.h"

namespace envmap::gl {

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
  // Gives the storage back (a new mirror): the next upload allocates what it needs, no more.
  void release_storage(const GlApi& gl, GLenum target) {
    if (capacity == 0) return;
    gl.BindBuffer(target, name);
    gl.BufferData(target, 0, nullptr, GL_DYNAMIC_DRAW);
    capacity = 0;
  }
};

struct Renderer::Gpu {
  OffscreenTarget target;        // the frame as read back
  OffscreenTarget supersampled;  // a supersampled frame's samples (FrameOptions::samples_per_axis)
  GLuint resolve_vbo = 0;        // one triangle covering the viewport, for the resolve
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
  PixelReadback readback;  // the pixel buffers of deferred frames (Renderer::start_frame)
};

// What every pass of one frame draws with: the pose and options, the camera's matrices, the room's
// box (for box projection, when the frame asks for it).
struct Renderer::FrameSetup {
  const Pose& pose;
  const FrameOptions& frame;
  glm::mat4 view;
  glm::mat4 view_proj;
  BoxProjection box;
  bool use_box = false;
};

// The frame's timings (FrameTimings), in milliseconds of the steady clock.
using FrameClock = std::chrono::steady_clock;
inline double ms_since(FrameClock::time_point t) {
  return std::chrono::duration<double, std::milli>(FrameClock::now() - t).count();
}

inline void set_mat4(const GlApi& gl, GLint location, const glm::mat4& m) {
  gl.UniformMatrix4fv(location, 1, GL_FALSE, glm::value_ptr(m));
}
inline void set_vec3(const GlApi& gl, GLint location, const glm::vec3& v) {
  gl.Uniform3fv(location, 1, glm::value_ptr(v));
}

// Bytes of `count` elements of `size` each, as a GL size; saturates (a limit of SIZE_MAX is none).
inline GLsizeiptr bytes_within(size_t count, size_t size) {
  const size_t most = static_cast<size_t>(std::numeric_limits<GLsizeiptr>::max());
  return static_cast<GLsizeiptr>(count > most / size ? most : count * size);
}

}  // namespace envmap::gl
