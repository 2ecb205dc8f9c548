#include "gl/cube_faces.h"

#include <algorithm>
#include <cassert>
#include <string>

namespace envmap::gl {

Status validate_cube_faces(const CubeFaces& faces) {
  const int n = faces[0].width;
  for (CubeFace f : kAllCubeFaces) {
    const Image& img = faces[static_cast<size_t>(face_index(f))];
    const std::string name = "cube face " + std::string(face_name(f));
    if (img.empty()) return Error{name + " is empty"};
    if (img.width != img.height)
      return Error{name + " is not square (" + std::to_string(img.width) + "x" + std::to_string(img.height) + ")"};
    if (img.width != n)
      return Error{name + " is " + std::to_string(img.width) + " texels wide, face +X is " + std::to_string(n)};
    if (img.rgba.size() != static_cast<size_t>(img.width) * static_cast<size_t>(img.height) * 4)
      return Error{name + " has the wrong byte count"};
  }
  return ok_status();
}

glm::vec4 sample_cube(const CubeFaces& faces, glm::vec3 d) {
  const CubeFace f = select_face(d);
  const glm::vec2 st = face_st(f, d);
  return sample_bilinear(faces[static_cast<size_t>(face_index(f))], st.x, st.y);
}

void box_downsample(const Image& in, Image& out) {
  assert(!in.empty());
  const int w = std::max(1, in.width / 2), h = std::max(1, in.height / 2);
  if (out.width != w || out.height != h) out = Image(w, h);
  for (int y = 0; y < h; ++y) {
    // Source rows of this output row: 2y, 2y+1, and the odd last row folded into the last output row.
    const int y0 = std::min(2 * y, in.height - 1);
    const int y1 = (y == h - 1) ? in.height - 1 : 2 * y + 1;
    for (int x = 0; x < w; ++x) {
      const int x0 = std::min(2 * x, in.width - 1);
      const int x1 = (x == w - 1) ? in.width - 1 : 2 * x + 1;
      unsigned sum[4] = {0, 0, 0, 0};
      unsigned count = 0;
      for (int sy = y0; sy <= y1; ++sy)
        for (int sx = x0; sx <= x1; ++sx) {
          const uint8_t* p = in.pixel(sx, sy);
          for (int c = 0; c < 4; ++c) sum[c] += p[c];
          ++count;
        }
      uint8_t* q = out.pixel(x, y);
      for (int c = 0; c < 4; ++c) q[c] = static_cast<uint8_t>((sum[c] + count / 2) / count);
    }
  }
}

}  // namespace envmap::gl
