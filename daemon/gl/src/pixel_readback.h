// Pixel-buffer readback: glReadPixels into a GL_PIXEL_PACK_BUFFER returns at once, and the copy out
// of the framebuffer runs on the GPU while the CPU goes on (the next frame's draw, the UV thread's
// work); a fence says when it is done, and the caller maps the buffer and copies the rows out, top
// first, straight into their destination (the daemon's memfd). One buffer per frame in flight, kept
// for the next frame of a size that fits. Needs GlCaps::pixel_buffer_readback. Private to the gl
// module: the renderer's deferred frames (Renderer::start_frame) are built on it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "common/result.h"
#include "gl/gl_api.h"

namespace envmap::gl {

class PixelReadback {
 public:
  // Reads the bound framebuffer's (0, 0, width, height) into a free buffer and fences it; returns
  // the buffer's slot, busy until finish() or release().
  Result<size_t> start(const GlApi& gl, int width, int height);
  // Waits for the slot's copy, then copies it into `rgba` (width * height * 4 bytes, row 0 top) and
  // frees the slot. The rows are reversed in that copy, so no pack extension is needed.
  Status finish(const GlApi& gl, size_t slot, std::span<uint8_t> rgba);
  // Frees the slot without reading it.
  void release(const GlApi& gl, size_t slot);
  // Deletes every buffer and fence (the context is current); forget(): the context died with them.
  void destroy(const GlApi& gl);
  void forget() { slots_.clear(); }

  uint64_t bytes() const;  // the buffers' storage, busy or kept

 private:
  struct Slot {
    GLuint buffer = 0;
    GlSyncHandle fence = nullptr;
    size_t capacity = 0;
    int width = 0, height = 0;
    bool busy = false;
  };
  void free_slot(const GlApi& gl, Slot& s);
  std::vector<Slot> slots_;
};

}  // namespace envmap::gl
