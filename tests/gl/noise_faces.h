// Six faces of seeded noise, for the GL suites: content nothing can shortcut, the same on every run.
#pragma once

#include <cstdint>
#include <random>

#include "gl/cube_faces.h"

namespace envmap::gl::testing {

// n x n faces of RGBA noise from `seed`; `opaque` keeps alpha at 255 (faces that are drawn).
inline CubeFaces noise_faces(int n, unsigned seed, bool opaque = false) {
  std::mt19937 rng(seed);
  CubeFaces faces;
  for (Image& img : faces) {
    img = Image(n, n);
    for (size_t i = 0; i < img.rgba.size(); ++i)
      img.rgba[i] = opaque && i % 4 == 3 ? uint8_t{255} : static_cast<uint8_t>(rng() & 0xff);
  }
  return faces;
}

}  // namespace envmap::gl::testing
