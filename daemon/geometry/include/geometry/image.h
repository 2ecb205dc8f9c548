// RGBA8 images, row 0 first (the top row of a PNG), and PNG files through libpng.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

#include "common/result.h"

namespace envmap {

// The largest width or height a PNG may declare before anything is allocated for it (a 16384^2 RGBA8
// image is 1 GiB; anything beyond is a hostile or broken file, not a cube face).
inline constexpr int kMaxImageDimension = 16384;

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4 bytes, rows top to bottom, no padding

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<size_t>(w) * static_cast<size_t>(h) * 4, 0) {}

  bool empty() const { return width == 0 || height == 0; }
  // width x height, and rgba holds exactly that many pixels (the invariant outside input can break).
  bool is(int w, int h) const {
    return width == w && height == h && w >= 0 && h >= 0 &&
           rgba.size() == static_cast<size_t>(w) * static_cast<size_t>(h) * 4;
  }
  uint8_t* pixel(int x, int y) {
    return &rgba[(static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)) * 4];
  }
  const uint8_t* pixel(int x, int y) const {
    return &rgba[(static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)) * 4];
  }
};

// One byte per pixel, 0 or 1, laid out like Image (row 0 first): the pixels a metric looks at.
struct Mask {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> bits;  // width * height bytes

  Mask() = default;
  Mask(int w, int h) : width(w), height(h), bits(static_cast<size_t>(w) * static_cast<size_t>(h), 0) {}

  bool empty() const { return width == 0 || height == 0; }
  uint8_t& at(int x, int y) { return bits[index(x, y)]; }
  uint8_t at(int x, int y) const { return bits[index(x, y)]; }
  size_t count() const;  // pixels set

 private:
  size_t index(int x, int y) const {
    return static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x);
  }
};

// Bilinear lookup at normalised (s, t) with texel centres at (i + 0.5)/N, clamped to the edge;
// returns components in [0, 255]. Both the ray tracer and the GL path sample this way.
// The image must not be empty and s, t must be finite (asserted).
glm::vec4 sample_bilinear(const Image& image, float s, float t);

// The image resampled to width x height, one bilinear sample at each new texel centre (a face
// brought to the atlas's face size; for large reductions, box-filter first to avoid aliasing).
Image resample_bilinear(const Image& image, int width, int height);

// Stores components in [0, 255] (clamped) rounded to the nearest byte: the inverse of a lookup, so
// that sampling a texel centre and storing it gives the texel back.
void put_pixel(Image& image, int x, int y, glm::vec4 rgba);

// PNG files. Writing takes the RGBA8 bytes as they are (alpha included). Reading converts any PNG
// (grey, palette, 16-bit, with or without alpha) to RGBA8 through libpng's simplified API. Errors
// name the path (or "PNG data") and carry libpng's message; a declared width or height of 0 or above
// kMaxImageDimension is refused before any pixel memory is allocated.
Status write_png(const std::string& path, const Image& image);
Result<Image> read_png(const std::string& path);
// Encodes to / decodes from memory (the daemon sends PNG frames; clients upload PNG faces).
Result<std::vector<uint8_t>> encode_png(const Image& image);
Result<Image> decode_png(const uint8_t* data, size_t size);

}  // namespace envmap
