#include "pixel_readback.h"

#include <cstring>
#include <string>

namespace envmap::gl {

namespace {

// GLES 3.0 / GL 3.2 tokens (GLES3/gl3.h), spelled here so that the module keeps to GLES 2's header.
constexpr GLenum kPixelPackBuffer = 0x88EB;
constexpr GLenum kStreamRead = 0x88E1;
constexpr GLbitfield kMapReadBit = 0x0001;
constexpr GLenum kSyncGpuCommandsComplete = 0x9117;
constexpr GLbitfield kSyncFlushCommandsBit = 0x0001;
constexpr GLenum kAlreadySignaled = 0x911A;
constexpr GLenum kConditionSatisfied = 0x911C;
constexpr GLenum kWaitFailed = 0x911D;
constexpr uint64_t kOneSecondNs = 1'000'000'000;

// A buffer larger than this is given back once read, as the daemon gives back a large frame image:
// one 8192x8192 frame does not keep 256 MiB of pixel buffer for good.
constexpr size_t kKeptBufferBytes = size_t{16} << 20;

}  // namespace

Result<size_t> PixelReadback::start(const GlApi& gl, int width, int height) {
  const size_t bytes = static_cast<size_t>(width) * static_cast<size_t>(height) * 4;
  // The smallest free buffer that holds the frame, else any free one (grown), else a new one.
  size_t chosen = slots_.size();
  auto better = [&](const Slot& candidate) {
    if (chosen == slots_.size()) return true;
    const Slot& current = slots_[chosen];
    const bool fits = candidate.capacity >= bytes, current_fits = current.capacity >= bytes;
    if (fits != current_fits) return fits;
    return fits && candidate.capacity < current.capacity;
  };
  for (size_t i = 0; i < slots_.size(); ++i)
    if (!slots_[i].busy && better(slots_[i])) chosen = i;
  if (chosen == slots_.size()) slots_.emplace_back();
  Slot& s = slots_[chosen];
  if (s.buffer == 0) gl.GenBuffers(1, &s.buffer);
  gl.BindBuffer(kPixelPackBuffer, s.buffer);
  if (s.capacity < bytes) {
    gl.BufferData(kPixelPackBuffer, static_cast<GLsizeiptr>(bytes), nullptr, kStreamRead);
    s.capacity = bytes;
  }
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);  // an offset into the buffer
  gl.BindBuffer(kPixelPackBuffer, 0);
  s.fence = gl.FenceSync(kSyncGpuCommandsComplete, 0);
  // Submitted now, so that the GPU draws and copies while the caller goes on; unflushed, the commands
  // could wait in the driver for the next frame's.
  gl.Flush();
  s.width = width;
  s.height = height;
  s.busy = true;
  if (Status st = check_gl(gl, "glReadPixels into a pixel buffer"); !st || s.fence == nullptr) {
    free_slot(gl, s);
    return st ? Error{"glFenceSync returned no fence"} : st.error();
  }
  return chosen;
}

Status PixelReadback::finish(const GlApi& gl, size_t slot, std::span<uint8_t> rgba) {
  Slot& s = slots_.at(slot);
  const size_t row = static_cast<size_t>(s.width) * 4;
  if (rgba.size() != row * static_cast<size_t>(s.height)) {
    free_slot(gl, s);
    return Error{"pixel readback: the destination holds " + std::to_string(rgba.size()) + " bytes, not " +
                 std::to_string(row * static_cast<size_t>(s.height))};
  }
  // The first wait flushes, so that a fence issued without a flush is sure to signal. A GPU that
  // takes more than a second per wait is asked again: the watchdog, not this loop, judges a hang.
  GLbitfield flags = kSyncFlushCommandsBit;
  for (;;) {
    const GLenum r = gl.ClientWaitSync(s.fence, flags, kOneSecondNs);
    if (r == kAlreadySignaled || r == kConditionSatisfied) break;
    if (r == kWaitFailed) {
      Status st = check_gl(gl, "glClientWaitSync");
      free_slot(gl, s);
      return st ? Error{"glClientWaitSync failed"} : st.error();
    }
    flags = 0;
  }
  gl.BindBuffer(kPixelPackBuffer, s.buffer);
  const auto* mapped = static_cast<const uint8_t*>(
      gl.MapBufferRange(kPixelPackBuffer, 0, static_cast<GLsizeiptr>(rgba.size()), kMapReadBit));
  Status copied = ok_status();
  if (mapped == nullptr) {
    copied = check_gl(gl, "glMapBufferRange of a pixel buffer");
    if (copied) copied = Error{"glMapBufferRange of a pixel buffer returned null"};
  } else {
    // GL's rows are bottom first; the destination's top first: one pass, reversed.
    for (int y = 0; y < s.height; ++y)
      std::memcpy(rgba.data() + static_cast<size_t>(y) * row, mapped + static_cast<size_t>(s.height - 1 - y) * row,
                  row);
    if (gl.UnmapBuffer(kPixelPackBuffer) == GL_FALSE)
      copied = Error{"glUnmapBuffer: the pixel buffer's contents were lost (a mode change); the frame is incomplete"};
  }
  gl.BindBuffer(kPixelPackBuffer, 0);
  free_slot(gl, s);
  if (copied) copied = check_gl(gl, "reading a pixel buffer");
  return copied;
}

void PixelReadback::release(const GlApi& gl, size_t slot) {
  if (slot < slots_.size()) free_slot(gl, slots_[slot]);
}

void PixelReadback::free_slot(const GlApi& gl, Slot& s) {
  if (s.fence != nullptr) gl.DeleteSync(s.fence);
  s.fence = nullptr;
  s.busy = false;
  if (s.capacity > kKeptBufferBytes && s.buffer != 0) {
    gl.DeleteBuffers(1, &s.buffer);
    s.buffer = 0;
    s.capacity = 0;
  }
}

void PixelReadback::destroy(const GlApi& gl) {
  for (Slot& s : slots_) {
    if (s.fence != nullptr) gl.DeleteSync(s.fence);
    if (s.buffer != 0) gl.DeleteBuffers(1, &s.buffer);
  }
  slots_.clear();
}

uint64_t PixelReadback::bytes() const {
  uint64_t total = 0;
  for (const Slot& s : slots_) total += s.capacity;
  return total;
}

}  // namespace envmap::gl
