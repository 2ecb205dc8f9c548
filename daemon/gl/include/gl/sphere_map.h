// The classic OpenGL sphere map, made from the cube faces for one view (the paper's baseline).
//
// GL_SPHERE_MAP texgen maps the eye-space reflection r of the unit vector u from the eye to the vertex
// (r = u - 2 n (n.u)) to s = rx/m + 1/2, t = ry/m + 1/2 with m = 2 sqrt(rx^2 + ry^2 + (rz + 1)^2).
// Inverting it: the texel at (s, t) shows the environment in the eye-space direction that a mirror
// ball with normal n = (2s - 1, 2t - 1, sqrt(1 - x^2 - y^2)) reflects the view axis (0, 0, -1) into,
// r = (2 nz nx, 2 nz ny, 2 nz^2 - 1); the world direction is the view rotation's inverse applied to r.
// The map is view dependent: it is rebuilt whenever the view rotates. Texels outside the disc take the
// rim's value (the direction straight behind), so bilinear lookups near the rim stay sane.
#pragma once

#include <glm/mat3x3.hpp>

#include "geometry/image.h"
#include "gl/cube_faces.h"

namespace envmap::gl {

// Fills `out` (size x size, storage reused) for a view whose world-to-eye rotation is `view_rotation`.
void build_sphere_map(const CubeFaces& faces, const glm::mat3& view_rotation, int size, Image& out);

}  // namespace envmap::gl
