#include "geometry/image.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>

#include <png.h>

namespace envmap {

size_t Mask::count() const {
  return static_cast<size_t>(std::count_if(bits.begin(), bits.end(), [](uint8_t b) { return b != 0; }));
}

void put_pixel(Image& image, int x, int y, glm::vec4 rgba) {
  uint8_t* p = image.pixel(x, y);
  for (int c = 0; c < 4; ++c) {
    // fmax first so that a NaN (a bug upstream) still lands on a defined byte.
    const float v = std::fmin(std::fmax(rgba[c], 0.0f), 255.0f);
    p[c] = static_cast<uint8_t>(std::lround(v));  // not (v + 0.5) truncated: 0.49999997f + 0.5f is 1
  }
}

glm::vec4 sample_bilinear(const Image& image, float s, float t) {
  assert(!image.empty());
  assert(image.rgba.size() == static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 4);
  assert(std::isfinite(s) && std::isfinite(t));
  // Keep the float-to-int conversion defined even for absurd inputs in release builds: anything
  // beyond one face width outside [0, 1] is clamped to the edge anyway.
  s = std::fmin(std::fmax(s, -1.0f), 2.0f);
  t = std::fmin(std::fmax(t, -1.0f), 2.0f);

  // Texel i's centre is at (i + 0.5)/N, so the continuous texel coordinate is s*N - 0.5.
  const float x = s * static_cast<float>(image.width) - 0.5f;
  const float y = t * static_cast<float>(image.height) - 0.5f;
  const float xf = std::floor(x), yf = std::floor(y);
  const float fx = x - xf, fy = y - yf;
  const int x0 = static_cast<int>(xf), y0 = static_cast<int>(yf);
  const int xa = std::clamp(x0, 0, image.width - 1), xb = std::clamp(x0 + 1, 0, image.width - 1);
  const int ya = std::clamp(y0, 0, image.height - 1), yb = std::clamp(y0 + 1, 0, image.height - 1);

  const uint8_t* p00 = image.pixel(xa, ya);
  const uint8_t* p10 = image.pixel(xb, ya);
  const uint8_t* p01 = image.pixel(xa, yb);
  const uint8_t* p11 = image.pixel(xb, yb);
  const float w00 = (1.0f - fx) * (1.0f - fy), w10 = fx * (1.0f - fy);
  const float w01 = (1.0f - fx) * fy, w11 = fx * fy;
  glm::vec4 out;
  for (int c = 0; c < 4; ++c) {
    out[c] = w00 * static_cast<float>(p00[c]) + w10 * static_cast<float>(p10[c]) + w01 * static_cast<float>(p01[c]) +
             w11 * static_cast<float>(p11[c]);
  }
  return out;
}

namespace {

// A png_image that is always released, whichever way the function leaves.
class PngImage {
 public:
  PngImage() {
    std::memset(&image_, 0, sizeof(image_));
    image_.version = PNG_IMAGE_VERSION;
  }
  ~PngImage() { png_image_free(&image_); }
  PngImage(const PngImage&) = delete;
  PngImage& operator=(const PngImage&) = delete;

  png_image* get() { return &image_; }
  png_image* operator->() { return &image_; }
  std::string message() const { return image_.message[0] != '\0' ? image_.message : "unknown libpng error"; }

 private:
  png_image image_;
};

Status check_writable(const std::string& what, const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.width > kMaxImageDimension || image.height > kMaxImageDimension)
    return Error{what + ": cannot write a " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                 " image (sizes must be 1.." + std::to_string(kMaxImageDimension) + ")"};
  if (image.rgba.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 4)
    return Error{what + ": pixel buffer holds " + std::to_string(image.rgba.size()) + " bytes, expected " +
                 std::to_string(static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 4)};
  return ok_status();
}

void describe_rgba8(PngImage& png, const Image& image) {
  png->width = static_cast<png_uint_32>(image.width);
  png->height = static_cast<png_uint_32>(image.height);
  png->format = PNG_FORMAT_RGBA;
}

// The header has been read: refuse absurd sizes, then decode every pixel as RGBA8.
Result<Image> finish_read(const std::string& what, PngImage& png) {
  const png_uint_32 w = png->width, h = png->height;
  if (w == 0 || h == 0 || w > static_cast<png_uint_32>(kMaxImageDimension) ||
      h > static_cast<png_uint_32>(kMaxImageDimension))
    return Error{what + ": image is " + std::to_string(w) + "x" + std::to_string(h) + ", sizes must be 1.." +
                 std::to_string(kMaxImageDimension)};
  png->format = PNG_FORMAT_RGBA;
  Image image(static_cast<int>(w), static_cast<int>(h));
  if (png_image_finish_read(png.get(), nullptr, image.rgba.data(), 0, nullptr) == 0)
    return Error{what + ": " + png.message()};
  return image;
}

}  // namespace

Status write_png(const std::string& path, const Image& image) {
  if (Status s = check_writable(path, image); !s) return s;
  PngImage png;
  describe_rgba8(png, image);
  if (png_image_write_to_file(png.get(), path.c_str(), 0, image.rgba.data(), 0, nullptr) == 0)
    return Error{path + ": " + png.message()};
  return ok_status();
}

Result<Image> read_png(const std::string& path) {
  PngImage png;
  if (png_image_begin_read_from_file(png.get(), path.c_str()) == 0) return Error{path + ": " + png.message()};
  return finish_read(path, png);
}

Result<std::vector<uint8_t>> encode_png(const Image& image) {
  static const std::string kWhat = "PNG encode";
  if (Status s = check_writable(kWhat, image); !s) return s.error();
  // First pass measures, second pass writes: the exact size is cheaper than the worst-case bound.
  PngImage png;
  describe_rgba8(png, image);
  png_alloc_size_t size = 0;
  if (png_image_write_to_memory(png.get(), nullptr, &size, 0, image.rgba.data(), 0, nullptr) == 0)
    return Error{kWhat + ": " + png.message()};
  std::vector<uint8_t> bytes(size);
  PngImage again;
  describe_rgba8(again, image);
  if (png_image_write_to_memory(again.get(), bytes.data(), &size, 0, image.rgba.data(), 0, nullptr) == 0)
    return Error{kWhat + ": " + again.message()};
  bytes.resize(size);
  return bytes;
}

Result<Image> decode_png(const uint8_t* data, size_t size) {
  static const std::string kWhat = "PNG data";
  if (data == nullptr || size == 0) return Error{kWhat + ": empty buffer"};
  PngImage png;
  if (png_image_begin_read_from_memory(png.get(), data, size) == 0) return Error{kWhat + ": " + png.message()};
  return finish_read(kWhat, png);
}

Image resample_bilinear(const Image& image, int width, int height) {
  assert(!image.empty() && width > 0 && height > 0);
  Image out(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const glm::vec4 c = sample_bilinear(image, (static_cast<float>(x) + 0.5f) / static_cast<float>(width),
                                          (static_cast<float>(y) + 0.5f) / static_cast<float>(height));
      uint8_t* p = out.pixel(x, y);
      for (int k = 0; k < 4; ++k) p[k] = static_cast<uint8_t>(std::lround(std::clamp(c[k], 0.0f, 255.0f)));
    }
  return out;
}

}  // namespace envmap
