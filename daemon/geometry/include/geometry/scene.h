// The paper's test scene, built in (no asset files): a box room whose six walls carry procedural
// textures, a mirror object inside it, the capture centre of the cube map, and the camera pose the
// scene is viewed from.
//
// Wall parametrisation. Wall F is the wall that directions with major axis F reach: wall +X is the
// plane x = max.x, wall -Y the plane y = min.y, and so on. A point p on wall F has wall coordinates
// (s, t) = face_st(F, q) with q = (p - room centre) / (room half extent), componentwise, i.e. the
// cube-face table of cube_face.h normalised over the wall rectangle. For a cube room centred on the
// capture centre, cube face F seen from the centre is therefore wall F's texture, texel for texel.
// Seen from inside the room a wall's glyph reads mirrored (the GL cube-map table is left-handed from
// the inside); in the mirror it reads the right way round.
//
// Camera convention (Pose): right-handed lookAt (glm::lookAt(eye, target, up)); vfov_deg is the full
// vertical field of view, the horizontal one follows from aspect = width / height; one ray through
// each pixel centre (the ray tracer's supersampled reference averages a grid of sub-pixel rays); image row 0 is the top of the picture, column 0 the left. The GL path renders the
// same picture with glm::perspective(vfov, aspect, near, far) * glm::lookAt(...) and flips rows on
// read-back (GL's row 0 is the bottom).
#pragma once

#include <array>
#include <variant>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "common/result.h"
#include "geometry/cube_face.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "geometry/transform.h"

namespace envmap {

struct Room {
  glm::vec3 min{-5.0f};
  glm::vec3 max{5.0f};
  glm::vec3 capture_centre{0.0f};  // where the cube map is captured from
};

// Finite, min < max on every axis, capture centre strictly inside.
Status validate_room(const Room& room);

bool strictly_inside(const Room& room, glm::vec3 p);

// Where a ray from inside the room leaves it.
struct WallHit {
  CubeFace wall = CubeFace::PosX;
  glm::vec2 st{0.0f};     // wall texture coordinates of the hit, in [0, 1]^2
  glm::vec3 point{0.0f};  // on the wall's plane exactly
  float distance = 0.0f;  // the ray parameter t of the hit, in units of |dir|
};

// The first wall the ray origin + t*dir (t >= 0) reaches. Ties at room edges and corners go by the
// cube-face tie rule (x, then y, then z), so from the centre of a cube room the wall is
// select_face(dir). origin should lie inside the room (points a rounding error outside are treated as
// on the wall); dir must be finite and non-zero (asserted). Rays parallel to a wall never reach it:
// nothing here divides by a zero component.
WallHit intersect_room(const Room& room, glm::vec3 origin, glm::vec3 dir);

// Wall coordinates of a point on (or next to) wall `wall`, clamped to [0, 1]^2.
glm::vec2 wall_st(const Room& room, CubeFace wall, glm::vec3 point);

// The procedural texture of one wall, size x size texels (size in [1, kMaxImageDimension], asserted).
// Every wall has its own base colour, a checker of its own frequency under a gentle brightness ramp, a
// big dark letter left of centre and a white dot near the (s, t) = (1, 0) corner; none of the six looks
// like another, or like itself mirrored or turned by a multiple of 90 degrees:
//   wall  colour   checker cells  letter
//   +X    red      4              R
//   -X    cyan     5              L
//   +Y    green    6              P
//   -Y    magenta  8              J
//   +Z    blue     10             F
//   -Z    yellow   12             G
Image make_wall_texture(CubeFace wall, int size);
std::array<Image, 6> make_wall_textures(int size);  // indexed by face_index

// The mirror object: an analytic sphere, or a mesh placed in the world by a transform.
struct MirrorSphere {
  glm::vec3 centre{0.0f};
  float radius = 1.0f;
};
struct MirrorMesh {
  Mesh mesh;                  // object space
  ObjectTransform transform;  // object to world
};
using MirrorObject = std::variant<MirrorSphere, MirrorMesh>;

inline constexpr int kDefaultWallSize = 512;

struct Scene {
  Room room;
  std::array<Image, 6> walls;  // wall textures, indexed by face_index; need not share one size
  MirrorObject mirror = MirrorSphere{};
};

// The paper's scene: the default room, make_wall_textures(wall_size), the unit mirror sphere at the
// centre.
Scene make_default_scene(int wall_size = kDefaultWallSize);

// The room validates, every wall texture is non-empty and consistent, the sphere radius is finite and
// positive, the mesh validates and is non-empty; the mirror object lies inside the room.
Status validate_scene(const Scene& scene);

// Bilinear lookup of a wall hit on the scene's wall textures, components in [0, 255].
glm::vec4 sample_wall(const Scene& scene, const WallHit& hit);

// What a ray from inside the room sees of the walls.
glm::vec4 trace_walls(const Scene& scene, glm::vec3 origin, glm::vec3 dir);

// The six cube faces seen from the room's capture centre, face_size x face_size each: one ray per
// texel centre through the face (the cube-face table), to the walls, bilinear lookup. This is the
// environment the GL path maps; for the default room and face_size equal to the wall size it equals
// the wall textures. Indexed by face_index. The scene must validate (asserted in debug builds).
std::array<Image, 6> render_cube_faces(const Scene& scene, int face_size);

// A camera pose. A default-constructed Pose is the documented default view of the paper's scene:
// slightly above and to the right of the sphere, looking at its centre.
struct Pose {
  glm::vec3 eye{0.6f, 1.2f, 3.2f};
  glm::vec3 target{0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float vfov_deg = 50.0f;
  int width = 512;
  int height = 512;
};

// Finite vectors, eye != target, up not parallel to the view direction, vfov in (0, 180), width and
// height in [1, kMaxImageDimension].
Status validate_pose(const Pose& pose);

struct Ray {
  glm::vec3 origin;
  glm::vec3 direction;  // unit length
};

// The pixel-centre rays of a pose, with the basis worked out once.
class Camera {
 public:
  static Result<Camera> from_pose(const Pose& pose);  // fails where validate_pose does

  const Pose& pose() const { return pose_; }
  int width() const { return pose_.width; }
  int height() const { return pose_.height; }

  // The ray through the centre of pixel (x, y), row 0 at the top. x, y in range (asserted).
  // It is ray_through(x + 0.5, y + 0.5), to the bit.
  Ray ray(int x, int y) const;

  // The ray through image point (px, py) in pixel units: pixel (x, y) covers [x, x + 1) x [y, y + 1),
  // so (0, 0) is the top-left corner of the picture. For the sub-pixel samples of a supersampled
  // reference (raytracer.h). px in [0, width], py in [0, height] (asserted).
  Ray ray_through(float px, float py) const;

  // The matrices that render the same picture with GL (see the convention above).
  glm::mat4 view_matrix() const;
  glm::mat4 projection_matrix(float near_plane, float far_plane) const;

 private:
  explicit Camera(const Pose& pose);
  Pose pose_;
  glm::vec3 forward_{0.0f}, right_{0.0f}, up_{0.0f};  // orthonormal
  float tan_half_x_ = 0.0f, tan_half_y_ = 0.0f;
};

}  // namespace envmap
