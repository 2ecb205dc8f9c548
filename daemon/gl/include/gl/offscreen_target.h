// An offscreen framebuffer: an RGBA8 colour texture (renderable on plain GLES 2, unlike an RGBA8
// renderbuffer) and a depth renderbuffer (24 bits where available, else 16), plus the readback.
#pragma once

#include "common/result.h"
#include "geometry/image.h"
#include "gl/gl_api.h"

namespace envmap::gl {

class OffscreenTarget {
 public:
  // Creates the objects, or resizes them in place when they exist (same names, new storage).
  Status create(const GlApi& gl, int width, int height);
  void release(const GlApi& gl);
  // After a context loss the names are gone with the context: forget them without GL calls.
  void abandon() { *this = OffscreenTarget{}; }

  bool valid() const { return framebuffer_ != 0; }
  int width() const { return width_; }
  int height() const { return height_; }
  GLuint framebuffer() const { return framebuffer_; }
  GLuint colour_texture() const { return colour_; }

  // Binds the framebuffer and sets the viewport to all of it.
  void bind(const GlApi& gl) const;

  enum class RowOrder {
    TopFirst,     // an envmap::Image of what the camera saw: row 0 = top (glReadPixels' rows flipped)
    BottomFirst,  // GL's own order; a cube-face render wants this, since its row 0 is t = 0
  };
  // Reads the colour buffer into `out`, reusing out's storage when it has the size already.
  Status read(const GlApi& gl, Image& out, RowOrder order) const;

 private:
  GLuint framebuffer_ = 0;
  GLuint colour_ = 0;
  GLuint depth_ = 0;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace envmap::gl
