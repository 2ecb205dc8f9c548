// Six face images of a cube map, indexed by face_index, in the cube_face.h convention (row 0 is t = 0,
// exactly what glTexImage2D uploads for a cube-map face), and the CPU operations on them.
#pragma once

#include <array>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "common/result.h"
#include "geometry/cube_face.h"
#include "geometry/image.h"

namespace envmap::gl {

using CubeFaces = std::array<Image, 6>;

// All six non-empty, square and of one size; the error names the first face at fault.
Status validate_cube_faces(const CubeFaces& faces);

// The bilinear sample (components 0..255) that direction d (non-zero) sees: its face by the tie rule,
// its (s, t), and sample_bilinear on that face, clamped to the face's edge (as the ray tracer does).
glm::vec4 sample_cube(const CubeFaces& faces, glm::vec3 d);

// 2x2 box filter to floor(w/2) x floor(h/2) (at least 1x1); an odd last row or column is folded into
// the last output texel, so every input texel counts. Reuses out's storage when the size matches.
void box_downsample(const Image& in, Image& out);

}  // namespace envmap::gl
