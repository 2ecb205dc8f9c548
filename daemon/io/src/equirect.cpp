#include "io/equirect.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

#include "geometry/cube_face.h"

namespace envmap::io {

namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

glm::dvec3 equirect_direction(glm::dvec2 uv) {
  const double lon = 2.0 * kPi * (uv.x - 0.5);
  const double lat = kPi * (0.5 - uv.y);
  const double c = std::cos(lat);
  return {c * std::sin(lon), std::sin(lat), -c * std::cos(lon)};
}

glm::dvec2 equirect_uv(glm::dvec3 d) {
  const double horizontal = std::hypot(d.x, d.z);
  const double lat = std::atan2(d.y, horizontal);
  // atan2(0, 0) is 0 on every libm we use, which puts the poles at u = 0.5.
  const double lon = std::atan2(d.x, -d.z);
  double u = lon / (2.0 * kPi) + 0.5;
  if (u >= 1.0) u -= 1.0;  // lon = pi exactly: the left edge, not one past the right
  return {u, 0.5 - lat / kPi};
}

glm::vec4 sample_equirect(const Image& panorama, glm::dvec2 uv) {
  const int w = panorama.width, h = panorama.height;
  const double x = uv.x * w - 0.5, y = uv.y * h - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = static_cast<float>(x - fx), ay = static_cast<float>(y - fy);
  // Longitude wraps: column -1 is column W-1. Latitude clamps to the polar rows.
  auto wrap = [w](double c) { return static_cast<int>(((static_cast<long long>(c) % w) + w) % w); };
  const int x0 = wrap(fx), x1 = wrap(fx + 1.0);
  const int y0 = std::clamp(static_cast<int>(fy), 0, h - 1), y1 = std::clamp(static_cast<int>(fy) + 1, 0, h - 1);
  auto texel = [&](int px, int py) {
    const uint8_t* p = panorama.pixel(px, py);
    return glm::vec4(p[0], p[1], p[2], p[3]);
  };
  const glm::vec4 top = texel(x0, y0) * (1.0f - ax) + texel(x1, y0) * ax;
  const glm::vec4 bottom = texel(x0, y1) * (1.0f - ax) + texel(x1, y1) * ax;
  return top * (1.0f - ay) + bottom * ay;
}

int equirect_face_size(const Image& panorama) { return std::clamp(panorama.height / 2, 1, kMaxFaceSize); }

Result<FaceImages> faces_from_equirect(const Image& panorama, int face_size) {
  const std::string size = std::to_string(panorama.width) + "x" + std::to_string(panorama.height);
  if (panorama.empty() || panorama.width < 0 || panorama.height < 0 ||
      panorama.rgba.size() != static_cast<size_t>(panorama.width) * static_cast<size_t>(panorama.height) * 4)
    return Error{"equirectangular panorama " + size + " is empty or inconsistent"};
  if (static_cast<int64_t>(panorama.width) != 2 * static_cast<int64_t>(panorama.height))
    return Error{"equirectangular panorama " + size + " is not 2:1 (width must be twice the height)"};
  if (face_size < 1 || face_size > kMaxFaceSize)
    return Error{"equirectangular panorama " + size + ": face size " + std::to_string(face_size) + " is outside [1, " +
                 std::to_string(kMaxFaceSize) + "]"};
  FaceImages faces;
  const double inv = 1.0 / face_size;
  for (CubeFace f : kAllCubeFaces) {
    Image& face = faces[static_cast<size_t>(face_index(f))];
    face = Image(face_size, face_size);
    for (int j = 0; j < face_size; ++j)
      for (int i = 0; i < face_size; ++i) {
        const glm::dvec3 d = face_direction(f, glm::dvec2((i + 0.5) * inv, (j + 0.5) * inv));
        put_pixel(face, i, j, sample_equirect(panorama, equirect_uv(d)));
      }
  }
  return faces;
}

}  // namespace envmap::io
