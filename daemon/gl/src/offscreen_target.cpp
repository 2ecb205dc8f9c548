#include "gl/offscreen_target.h"

#include <algorithm>
#include <cassert>
#include <string>

namespace envmap::gl {
namespace {

constexpr GLenum kDepth24 = 0x81A6;  // GL_DEPTH_COMPONENT24(_OES): same value in GLES and desktop

std::string framebuffer_status_name(GLenum status) {
  switch (status) {
    case GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT: return "GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT: return "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_DIMENSIONS: return "GL_FRAMEBUFFER_INCOMPLETE_DIMENSIONS";
    case GL_FRAMEBUFFER_UNSUPPORTED: return "GL_FRAMEBUFFER_UNSUPPORTED";
    default: return gl_error_name(status);
  }
}

}  // namespace

Status OffscreenTarget::create(const GlApi& gl, int width, int height) {
  assert(width > 0 && height > 0);
  GLint max_size = 0;
  gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width > max_size || height > max_size)
    return Error{"offscreen target " + std::to_string(width) + "x" + std::to_string(height) +
                 " exceeds GL_MAX_RENDERBUFFER_SIZE " + std::to_string(max_size)};
  if (framebuffer_ == 0) {
    gl.GenFramebuffers(1, &framebuffer_);
    gl.GenTextures(1, &colour_);
    gl.GenRenderbuffers(1, &depth_);
  }
  width_ = width;
  height_ = height;
  gl.BindTexture(GL_TEXTURE_2D, colour_);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  gl.BindRenderbuffer(GL_RENDERBUFFER, depth_);
  gl.RenderbufferStorage(GL_RENDERBUFFER, gl.caps.depth24 ? kDepth24 : GL_DEPTH_COMPONENT16, width, height);
  gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colour_, 0);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
  const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    return Error{"offscreen framebuffer incomplete: " + framebuffer_status_name(status)};
  return check_gl(gl, "creating the offscreen target");
}

void OffscreenTarget::release(const GlApi& gl) {
  if (framebuffer_ != 0) {
    gl.DeleteFramebuffers(1, &framebuffer_);
    gl.DeleteTextures(1, &colour_);
    gl.DeleteRenderbuffers(1, &depth_);
  }
  abandon();
}

void OffscreenTarget::bind(const GlApi& gl) const {
  assert(valid());
  gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  gl.Viewport(0, 0, width_, height_);
}

Status OffscreenTarget::read(const GlApi& gl, Image& out, RowOrder order) const {
  assert(valid());
  if (out.width != width_ || out.height != height_) out = Image(width_, height_);
  gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
  if (Status s = check_gl(gl, "glReadPixels"); !s) return s;
  if (order == RowOrder::TopFirst) {
    // glReadPixels returns the bottom row first; swap rows in place (no scratch allocation).
    const size_t row = static_cast<size_t>(width_) * 4;
    for (int y = 0; y < height_ / 2; ++y) {
      uint8_t* a = out.rgba.data() + static_cast<size_t>(y) * row;
      uint8_t* b = out.rgba.data() + static_cast<size_t>(height_ - 1 - y) * row;
      std::swap_ranges(a, a + row, b);
    }
  }
  return ok_status();
}

}  // namespace envmap::gl
