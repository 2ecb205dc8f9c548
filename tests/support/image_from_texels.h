// An image built texel by texel from a formula of the texel's position: the synthetic images of the
// image and codec suites (test patterns, gradients) are each one such formula, and this is the loop
// they share.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>

#include "geometry/image.h"

namespace envmap::test {

// A w x h image whose texel (x, y) is rgba(x, y), an std::array<uint8_t, 4> (R, G, B, A).
template <class F>
Image image_from_texels(int w, int h, F&& rgba) {
  Image image(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::array<uint8_t, 4> texel = rgba(x, y);
      std::memcpy(image.pixel(x, y), texel.data(), texel.size());
    }
  return image;
}

}  // namespace envmap::test
