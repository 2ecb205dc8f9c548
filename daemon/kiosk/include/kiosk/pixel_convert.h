// Camera pixel formats to RGBA8. libcamera hands out buffers in the sensor pipeline's format; the
// atlas wants RGBA8. The formats are the ones UVC webcams and simple pipelines offer (Debian's
// libcamera 0.0.3 "uvcvideo" and "simple" pipelines); MJPEG is not among them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/result.h"
#include "geometry/image.h"

namespace envmap::kiosk {

// Named by their DRM fourcc, as libcamera names them. Memory byte order in the comments.
enum class PixelLayout {
  XRGB8888,  // B G R X
  XBGR8888,  // R G B X
  ARGB8888,  // B G R A
  ABGR8888,  // R G B A
  RGB888,    // B G R
  BGR888,    // R G B
  YUYV,      // Y0 U Y1 V: 4:2:2, two pixels per four bytes
  NV12,      // Y plane, then interleaved U V at half resolution in both directions
};

std::string_view layout_name(PixelLayout layout);

struct Plane {
  const uint8_t* data = nullptr;
  size_t size = 0;    // bytes available from data
  size_t stride = 0;  // bytes per row
};

// Converts a width x height frame (one plane, or two for NV12) to RGBA8 (alpha 255). YUV uses
// BT.601 limited range, what UVC cameras send. Errors name a plane too small for the geometry.
Result<Image> convert_to_rgba(PixelLayout layout, int width, int height, const Plane* planes, size_t plane_count);

}  // namespace envmap::kiosk
