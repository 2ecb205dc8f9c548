// Equirectangular (latitude-longitude) panoramas, resampled to the six cube faces.
//
// Convention (world axes as everywhere in the project; +Y up):
//   u = (x + 0.5) / W across the image, v = (y + 0.5) / H down it (row 0 is the top);
//   longitude  lon = 2 pi (u - 0.5)   in [-pi, pi): 0 at the image centre, growing to the right;
//   latitude   lat = pi (0.5 - v)     in [-pi/2, pi/2]: +pi/2 (the top row) is +Y;
//   direction  d = (cos lat sin lon,  sin lat,  -cos lat cos lon).
// So the centre of the panorama looks along -Z (the default camera's view direction, right-handed
// lookAt), a quarter to the right is +X, the left and right edges meet at +Z, a quarter to the left
// is -X. Seen from inside the sphere, facing -Z with +Y up, the panorama reads the right way round:
// the convention of most 360-degree photos and of Blender's and three.js's equirectangular worlds up
// to which axis the centre faces.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/image.h"
#include "io/face_images.h"

namespace envmap::io {

// The unit direction at normalised panorama coordinates (u, v) (see above).
glm::dvec3 equirect_direction(glm::dvec2 uv);
// Its inverse for any non-zero d: u in [0, 1), v in [0, 1]. At the poles u is 0.5.
glm::dvec2 equirect_uv(glm::dvec3 d);

// Bilinear lookup at (u, v), texel centres at (i + 0.5)/W, wrapping across the left/right edge (it is
// one meridian) and clamped at the top and bottom rows; components in [0, 255].
glm::vec4 sample_equirect(const Image& panorama, glm::dvec2 uv);

// The face size that keeps the panorama's resolution at the face centres: a face spans 90 degrees,
// which is H/2 rows of the panorama. Clamped to [1, kMaxFaceSize].
int equirect_face_size(const Image& panorama);

// Six faces of face_size (in [1, kMaxFaceSize]), each texel the bilinear sample of the panorama in
// the direction of its centre (face_direction). The panorama must be exactly 2:1 (W = 2H); anything
// else, an empty or inconsistent image, or a bad face size, is an error naming the size.
Result<FaceImages> faces_from_equirect(const Image& panorama, int face_size);

}  // namespace envmap::io
