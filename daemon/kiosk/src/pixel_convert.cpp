#include "kiosk/pixel_convert.h"

#include <algorithm>

namespace envmap::kiosk {

std::string_view layout_name(PixelLayout layout) {
  switch (layout) {
    case PixelLayout::XRGB8888: return "XRGB8888";
    case PixelLayout::XBGR8888: return "XBGR8888";
    case PixelLayout::ARGB8888: return "ARGB8888";
    case PixelLayout::ABGR8888: return "ABGR8888";
    case PixelLayout::RGB888: return "RGB888";
    case PixelLayout::BGR888: return "BGR888";
    case PixelLayout::YUYV: return "YUYV";
    case PixelLayout::NV12: return "NV12";
  }
  return "?";
}

namespace {

uint8_t clamp_byte(int v) { return static_cast<uint8_t>(std::clamp(v, 0, 255)); }

// BT.601 limited range, integer form (coefficients scaled by 256).
void yuv_to_rgba(int y, int u, int v, uint8_t* out) {
  const int c = 298 * (y - 16), d = u - 128, e = v - 128;
  out[0] = clamp_byte((c + 409 * e + 128) >> 8);
  out[1] = clamp_byte((c - 100 * d - 208 * e + 128) >> 8);
  out[2] = clamp_byte((c + 516 * d + 128) >> 8);
  out[3] = 255;
}

size_t bytes_per_pixel(PixelLayout l) {
  switch (l) {
    case PixelLayout::RGB888:
    case PixelLayout::BGR888: return 3;
    case PixelLayout::YUYV: return 2;
    case PixelLayout::NV12: return 1;
    default: return 4;
  }
}

// Where a packed RGB layout keeps its channels in memory. The names are DRM fourcc's, which name a
// little-endian word from its high byte: XRGB8888 is B, G, R, X in memory; RGB888 is B, G, R.
struct PackedChannels {
  size_t bytes = 4;  // per pixel
  size_t red = 0, blue = 2;
  bool alpha = false;
};

PackedChannels packed_channels(PixelLayout l) {
  const bool blue_first = l == PixelLayout::XRGB8888 || l == PixelLayout::ARGB8888 || l == PixelLayout::RGB888;
  return {.bytes = bytes_per_pixel(l),
          .red = blue_first ? size_t{2} : size_t{0},
          .blue = blue_first ? size_t{0} : size_t{2},
          .alpha = l == PixelLayout::ARGB8888 || l == PixelLayout::ABGR8888};
}

bool plane_fits(const Plane& p, size_t row_bytes, size_t rows) {
  return p.data && p.stride >= row_bytes && rows > 0 && p.size >= p.stride * (rows - 1) + row_bytes;
}

}  // namespace

Result<Image> convert_to_rgba(PixelLayout layout, int width, int height, const Plane* planes, size_t plane_count) {
  if (width <= 0 || height <= 0 || width > kMaxImageDimension || height > kMaxImageDimension)
    return Error{"camera frame: bad size " + std::to_string(width) + "x" + std::to_string(height)};
  const size_t w = static_cast<size_t>(width), h = static_cast<size_t>(height);
  const size_t needed_planes = layout == PixelLayout::NV12 ? 2 : 1;
  if (plane_count < needed_planes)
    return Error{"camera frame: " + std::string(layout_name(layout)) + " needs " + std::to_string(needed_planes) +
                 " planes"};
  if (!plane_fits(planes[0], w * bytes_per_pixel(layout), h))
    return Error{"camera frame: plane 0 too small for " + std::to_string(width) + "x" + std::to_string(height) + " " +
                 std::string(layout_name(layout))};
  if (layout == PixelLayout::NV12 && !plane_fits(planes[1], (w + 1) / 2 * 2, (h + 1) / 2))
    return Error{"camera frame: NV12 chroma plane too small"};

  const PackedChannels packed = packed_channels(layout);
  Image out(width, height);
  for (size_t y = 0; y < h; ++y) {
    const uint8_t* row = planes[0].data + y * planes[0].stride;
    uint8_t* dst = out.pixel(0, static_cast<int>(y));
    for (size_t x = 0; x < w; ++x, dst += 4) {
      switch (layout) {
        case PixelLayout::XRGB8888:
        case PixelLayout::ARGB8888:
        case PixelLayout::XBGR8888:
        case PixelLayout::ABGR8888:
        case PixelLayout::RGB888:
        case PixelLayout::BGR888: {
          const uint8_t* p = row + packed.bytes * x;
          dst[0] = p[packed.red], dst[1] = p[1], dst[2] = p[packed.blue];
          dst[3] = packed.alpha ? p[3] : 255;
          break;
        }
        case PixelLayout::YUYV: {
          const uint8_t* pair = row + 4 * (x / 2);  // an odd last pixel uses its pair's chroma
          const size_t yi = (x % 2 == 0) ? 0 : 2;
          const size_t avail = planes[0].stride;
          const int u = 4 * (x / 2) + 1 < avail ? pair[1] : 128;
          const int v = 4 * (x / 2) + 3 < avail ? pair[3] : 128;
          yuv_to_rgba(pair[yi], u, v, dst);
          break;
        }
        case PixelLayout::NV12: {
          const uint8_t* uv = planes[1].data + (y / 2) * planes[1].stride + (x / 2) * 2;
          yuv_to_rgba(row[x], uv[0], uv[1], dst);
          break;
        }
      }
    }
  }
  return out;
}

}  // namespace envmap::kiosk
