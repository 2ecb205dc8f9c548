#include "gl/sphere_map.h"

#include <cassert>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

namespace envmap::gl {

void build_sphere_map(const CubeFaces& faces, const glm::mat3& view_rotation, int size, Image& out) {
  assert(size > 0);
  if (out.width != size || out.height != size) out = Image(size, size);
  const glm::mat3 eye_to_world = glm::transpose(view_rotation);  // a rotation's inverse
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      float x = 2.0f * (static_cast<float>(i) + 0.5f) / static_cast<float>(size) - 1.0f;
      float y = 2.0f * (static_cast<float>(j) + 0.5f) / static_cast<float>(size) - 1.0f;
      float rr = x * x + y * y;
      if (rr > 1.0f) {  // outside the disc: the rim
        const float k = 1.0f / std::sqrt(rr);
        x *= k;
        y *= k;
        rr = 1.0f;
      }
      const float nz = std::sqrt(std::fmax(0.0f, 1.0f - rr));
      glm::vec3 r_eye(2.0f * nz * x, 2.0f * nz * y, 2.0f * nz * nz - 1.0f);
      const glm::vec4 c = sample_cube(faces, eye_to_world * r_eye);
      uint8_t* p = out.pixel(i, j);
      for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(std::fmin(c[k] + 0.5f, 255.0f));
      p[3] = 255;
    }
}

}  // namespace envmap::gl
