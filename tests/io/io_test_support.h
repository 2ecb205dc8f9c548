// Shared by the io suites: synthetic faces whose colour says which face they are and whose marker says
// how they are turned, direction-encoded faces, and a scratch directory for files.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "geometry/cube_face.h"
#include "geometry/image.h"
#include "io/face_images.h"

namespace envmap::io::testing {

// One colour per face, none alike.
inline constexpr std::array<std::array<uint8_t, 3>, 6> kFaceColours = {
    {{200, 40, 40}, {40, 200, 200}, {40, 200, 40}, {200, 40, 200}, {40, 40, 200}, {200, 200, 40}}};

// Texel (1, 3) of a face is white, (N-2, 1) is black: no turn or mirror of the square maps both onto
// themselves (for N >= 6), so a face extracted turned or flipped fails the comparison.
inline Image marked_face(int face, int n) {
  Image img(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      uint8_t* p = img.pixel(x, y);
      p[0] = kFaceColours[static_cast<size_t>(face)][0];
      p[1] = kFaceColours[static_cast<size_t>(face)][1];
      p[2] = kFaceColours[static_cast<size_t>(face)][2];
      p[3] = 255;
    }
  auto set = [&](int x, int y, uint8_t v) {
    uint8_t* p = img.pixel(x, y);
    p[0] = p[1] = p[2] = v;
  };
  set(1, 3, 255);
  set(n - 2, 1, 0);
  return img;
}

inline FaceImages marked_faces(int n) {
  FaceImages faces;
  for (int f = 0; f < 6; ++f) faces[static_cast<size_t>(f)] = marked_face(f, n);
  return faces;
}

// A unit direction as a colour, (d + 1) * 127.5 per component, and back.
inline void put_direction(Image& img, int x, int y, glm::dvec3 d) {
  d = glm::normalize(d);
  uint8_t* p = img.pixel(x, y);
  for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(std::lround((d[k] + 1.0) * 127.5));
  p[3] = 255;
}
inline glm::dvec3 get_direction(const Image& img, int x, int y) {
  const uint8_t* p = img.pixel(x, y);
  return glm::normalize(glm::dvec3(p[0], p[1], p[2]) / 127.5 - 1.0);
}
inline double angle_deg(glm::dvec3 a, glm::dvec3 b) {
  return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0)) * 180.0 /
         3.14159265358979323846;
}

// Faces whose every texel holds the direction of its centre.
inline FaceImages direction_faces(int n) {
  FaceImages faces;
  for (CubeFace f : kAllCubeFaces) {
    Image& img = faces[static_cast<size_t>(face_index(f))];
    img = Image(n, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) put_direction(img, i, j, face_direction(f, glm::dvec2((i + 0.5) / n, (j + 0.5) / n)));
  }
  return faces;
}

inline bool same_image(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.rgba == b.rgba;
}

// A fresh directory under the test output directory.
inline std::string scratch_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(ENVMAP_TEST_OUTPUT_DIR) / "io" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace envmap::io::testing
