#include "geometry/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat3x3.hpp>

#include "geometry/vector_util.h"

namespace envmap {

namespace {

std::string to_string(glm::vec3 v) {
  return "(" + std::to_string(v.x) + ", " + std::to_string(v.y) + ", " + std::to_string(v.z) + ")";
}

}  // namespace

// ---------------------------------------------------------------------------------------------- room

Status validate_room(const Room& room) {
  if (!finite(room.min) || !finite(room.max) || !finite(room.capture_centre))
    return Error{"room: corners and capture centre must be finite"};
  for (int i = 0; i < 3; ++i)
    if (!(room.min[i] < room.max[i]))
      return Error{"room: min " + to_string(room.min) + " must be below max " + to_string(room.max) + " on every axis"};
  if (!strictly_inside(room, room.capture_centre))
    return Error{"room: capture centre " + to_string(room.capture_centre) + " is not inside the room"};
  return ok_status();
}

bool strictly_inside(const Room& room, glm::vec3 p) {
  for (int i = 0; i < 3; ++i)
    if (!(p[i] > room.min[i] && p[i] < room.max[i])) return false;
  return true;
}

glm::vec2 wall_st(const Room& room, CubeFace wall, glm::vec3 point) {
  const glm::vec3 mid = 0.5f * (room.min + room.max);
  const glm::vec3 half = 0.5f * (room.max - room.min);
  glm::vec3 q = (point - mid) / half;
  // The point is on the wall's plane: its major component is exactly +-1, whatever rounding did.
  const int axis = face_axis(wall);
  q[axis] = face_is_positive(wall) ? 1.0f : -1.0f;
  return face_st(wall, q);  // clamps to [0, 1]
}

WallHit intersect_room(const Room& room, glm::vec3 origin, glm::vec3 dir) {
  assert(finite(dir) && (dir.x != 0.0f || dir.y != 0.0f || dir.z != 0.0f));
  float best = std::numeric_limits<float>::infinity();
  int axis = 0;
  for (int i = 0; i < 3; ++i) {
    float t;
    if (dir[i] > 0.0f)
      t = (room.max[i] - origin[i]) / dir[i];
    else if (dir[i] < 0.0f)
      t = (room.min[i] - origin[i]) / dir[i];
    else
      continue;  // parallel to both walls of this axis: reaches neither
    // Strictly smaller: on a tie the earlier axis wins, as in the cube-face tie rule.
    if (t < best) {
      best = t;
      axis = i;
    }
  }
  // An origin a rounding error beyond a wall gives a slightly negative t: it is on that wall.
  best = std::fmax(best, 0.0f);
  WallHit hit;
  hit.wall = static_cast<CubeFace>(2 * axis + (dir[axis] > 0.0f ? 0 : 1));
  hit.distance = best;
  hit.point = origin + best * dir;
  hit.point[axis] = dir[axis] > 0.0f ? room.max[axis] : room.min[axis];
  hit.st = wall_st(room, hit.wall, hit.point);
  return hit;
}

// ------------------------------------------------------------------------------------- wall textures

namespace {

// 5x7 bitmaps, rows top to bottom, bit 4 the leftmost column. Letters without any mirror or rotation
// symmetry, so a flipped or turned face cannot pass for a correct one.
using Glyph = std::array<uint8_t, 7>;
constexpr Glyph kGlyphR = {0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001};
constexpr Glyph kGlyphL = {0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111};
constexpr Glyph kGlyphP = {0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000};
constexpr Glyph kGlyphJ = {0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100};
constexpr Glyph kGlyphF = {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000};
constexpr Glyph kGlyphG = {0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111};

struct WallDesign {
  glm::vec3 base;  // 0..255
  int checker_cells;
  Glyph glyph;
};

constexpr std::array<WallDesign, 6> kWallDesigns = {{
    {{205.0f, 70.0f, 60.0f}, 4, kGlyphR},    // +X red
    {{60.0f, 185.0f, 195.0f}, 5, kGlyphL},   // -X cyan
    {{80.0f, 190.0f, 80.0f}, 6, kGlyphP},    // +Y green
    {{190.0f, 80.0f, 185.0f}, 8, kGlyphJ},   // -Y magenta
    {{70.0f, 100.0f, 215.0f}, 10, kGlyphF},  // +Z blue
    {{225.0f, 200.0f, 70.0f}, 12, kGlyphG},  // -Z yellow
}};

// The glyph's box in (s, t): left of centre and above it, so it is not symmetric about either axis
// of the wall even before the letter's own shape.
constexpr float kGlyphLeft = 0.16f, kGlyphTop = 0.12f, kGlyphCell = 0.09f;  // 5 x 7 cells
constexpr glm::vec2 kDotCentre{0.84f, 0.16f};
constexpr float kDotRadius = 0.07f;

bool glyph_covers(const Glyph& glyph, float s, float t) {
  const float cx = (s - kGlyphLeft) / kGlyphCell, cy = (t - kGlyphTop) / kGlyphCell;
  if (cx < 0.0f || cy < 0.0f || cx >= 5.0f || cy >= 7.0f) return false;
  const int col = static_cast<int>(cx), row = static_cast<int>(cy);
  return ((glyph[static_cast<size_t>(row)] >> (4 - col)) & 1) != 0;
}

glm::vec3 wall_colour(const WallDesign& design, float s, float t) {
  if (glyph_covers(design.glyph, s, t)) return glm::vec3(28.0f);
  const glm::vec2 to_dot = glm::vec2(s, t) - kDotCentre;
  if (glm::dot(to_dot, to_dot) < kDotRadius * kDotRadius) return glm::vec3(250.0f);
  const float k = static_cast<float>(design.checker_cells);
  const int cell = static_cast<int>(s * k) + static_cast<int>(t * k);
  const float checker = (cell & 1) != 0 ? 0.72f : 1.0f;
  // A brightness ramp over the whole wall: no two texels of one checker cell are alike, so a small
  // error in the sampled direction shows up in the image error everywhere, not only at cell edges.
  const float ramp = 0.80f + 0.20f * s * (1.0f - 0.5f * t);
  return design.base * (checker * ramp);
}

}  // namespace

Image make_wall_texture(CubeFace wall, int size) {
  assert(size >= 1 && size <= kMaxImageDimension);
  const WallDesign& design = kWallDesigns[static_cast<size_t>(face_index(wall))];
  Image image(size, size);
  const float inv = 1.0f / static_cast<float>(size);
  for (int j = 0; j < size; ++j) {
    for (int i = 0; i < size; ++i) {
      const float s = (static_cast<float>(i) + 0.5f) * inv, t = (static_cast<float>(j) + 0.5f) * inv;
      put_pixel(image, i, j, glm::vec4(wall_colour(design, s, t), 255.0f));
    }
  }
  return image;
}

std::array<Image, 6> make_wall_textures(int size) {
  std::array<Image, 6> walls;
  for (CubeFace f : kAllCubeFaces) walls[static_cast<size_t>(face_index(f))] = make_wall_texture(f, size);
  return walls;
}

// ---------------------------------------------------------------------------------------------- scene

Scene make_default_scene(int wall_size) {
  Scene scene;
  scene.walls = make_wall_textures(wall_size);
  return scene;
}

namespace {

Status validate_mirror(const Room& room, const MirrorSphere& sphere) {
  if (!finite(sphere.centre) || !std::isfinite(sphere.radius) || !(sphere.radius > 0.0f))
    return Error{"mirror sphere: centre must be finite and radius finite and positive"};
  for (int i = 0; i < 3; ++i)
    if (!(sphere.centre[i] - sphere.radius > room.min[i] && sphere.centre[i] + sphere.radius < room.max[i]))
      return Error{"mirror sphere: does not fit inside the room"};
  return ok_status();
}

Status validate_mirror(const Room& room, const MirrorMesh& mirror) {
  if (Status s = validate_mesh(mirror.mesh); !s) return Error{"mirror mesh: " + s.error().message};
  if (mirror.mesh.triangle_count() == 0) return Error{"mirror mesh: has no triangles"};
  const glm::mat4& m = mirror.transform.model();
  for (size_t i = 0; i < mirror.mesh.positions.size(); ++i) {
    const glm::vec3 p = glm::vec3(m * glm::vec4(mirror.mesh.positions[i], 1.0f));
    if (!finite(p) || !strictly_inside(room, p))
      return Error{"mirror mesh: vertex " + std::to_string(i) + " lies outside the room at " + to_string(p)};
  }
  return ok_status();
}

}  // namespace

Status validate_scene(const Scene& scene) {
  if (Status s = validate_room(scene.room); !s) return s;
  for (CubeFace f : kAllCubeFaces) {
    const Image& wall = scene.walls[static_cast<size_t>(face_index(f))];
    if (wall.empty() || wall.rgba.size() != static_cast<size_t>(wall.width) * static_cast<size_t>(wall.height) * 4)
      return Error{"wall " + std::string(face_name(f)) + ": texture is empty or inconsistent"};
  }
  return std::visit([&](const auto& mirror) { return validate_mirror(scene.room, mirror); }, scene.mirror);
}

glm::vec4 sample_wall(const Scene& scene, const WallHit& hit) {
  return sample_bilinear(scene.walls[static_cast<size_t>(face_index(hit.wall))], hit.st.x, hit.st.y);
}

glm::vec4 trace_walls(const Scene& scene, glm::vec3 origin, glm::vec3 dir) {
  return sample_wall(scene, intersect_room(scene.room, origin, dir));
}

std::array<Image, 6> render_cube_faces(const Scene& scene, int face_size) {
  assert(face_size >= 1 && face_size <= kMaxImageDimension);
  assert(validate_scene(scene).ok());
  std::array<Image, 6> faces;
  const float inv = 1.0f / static_cast<float>(face_size);
  for (CubeFace f : kAllCubeFaces) {
    Image& face = faces[static_cast<size_t>(face_index(f))];
    face = Image(face_size, face_size);
    for (int j = 0; j < face_size; ++j) {
      for (int i = 0; i < face_size; ++i) {
        const glm::vec2 st((static_cast<float>(i) + 0.5f) * inv, (static_cast<float>(j) + 0.5f) * inv);
        put_pixel(face, i, j, trace_walls(scene, scene.room.capture_centre, face_direction(f, st)));
      }
    }
  }
  return faces;
}

// --------------------------------------------------------------------------------------------- camera

Status validate_pose(const Pose& pose) {
  if (!finite(pose.eye) || !finite(pose.target) || !finite(pose.up))
    return Error{"pose: eye, target and up must be finite"};
  // The camera is built in binary32 (SPEC.md §5.6): the squared distance must be a normal float, so
  // eye and target may be from about 1e-19 to 1e19 apart.
  const glm::vec3 forward = pose.target - pose.eye;
  const float distance_squared = glm::dot(forward, forward);
  if (!(distance_squared >= std::numeric_limits<float>::min()))
    return Error{"pose: eye and target coincide at " + to_string(pose.eye) + " (closer than about 1e-19)"};
  if (!std::isfinite(distance_squared))
    return Error{"pose: eye and target are too far apart for single precision (over about 1e19)"};
  const glm::vec3 side = glm::cross(glm::normalize(forward), pose.up);
  // Relative to |up|: an up within ~0.06 degrees of the view direction leaves no usable basis.
  if (!(glm::length(side) > 1e-3f * glm::length(pose.up)))
    return Error{"pose: up " + to_string(pose.up) + " is parallel to the view direction"};
  if (!(pose.vfov_deg > 0.0f && pose.vfov_deg < 180.0f))
    return Error{"pose: vfov_deg " + std::to_string(pose.vfov_deg) + " is not in (0, 180)"};
  if (pose.width < 1 || pose.height < 1 || pose.width > kMaxImageDimension || pose.height > kMaxImageDimension)
    return Error{"pose: image size " + std::to_string(pose.width) + "x" + std::to_string(pose.height) +
                 " is not in 1.." + std::to_string(kMaxImageDimension)};
  return ok_status();
}

Result<Camera> Camera::from_pose(const Pose& pose) {
  if (Status s = validate_pose(pose); !s) return s.error();
  return Camera(pose);
}

Camera::Camera(const Pose& pose) : pose_(pose) {
  // The same basis as glm::lookAt: forward f, right s = f x up, true up u = s x f.
  forward_ = glm::normalize(pose.target - pose.eye);
  right_ = glm::normalize(glm::cross(forward_, pose.up));
  up_ = glm::cross(right_, forward_);
  tan_half_y_ = std::tan(glm::radians(pose.vfov_deg) * 0.5f);
  tan_half_x_ = tan_half_y_ * static_cast<float>(pose.width) / static_cast<float>(pose.height);
}

Ray Camera::ray(int x, int y) const {
  assert(x >= 0 && x < pose_.width && y >= 0 && y < pose_.height);
  return ray_through(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
}

Ray Camera::ray_through(float px, float py) const {
  assert(px >= 0.0f && px <= static_cast<float>(pose_.width) && py >= 0.0f && py <= static_cast<float>(pose_.height));
  const float ndc_x = 2.0f * px / static_cast<float>(pose_.width) - 1.0f;
  const float ndc_y = 1.0f - 2.0f * py / static_cast<float>(pose_.height);  // row 0 on top
  const glm::vec3 d = forward_ + (ndc_x * tan_half_x_) * right_ + (ndc_y * tan_half_y_) * up_;
  return {pose_.eye, glm::normalize(d)};
}

glm::mat4 Camera::view_matrix() const { return glm::lookAt(pose_.eye, pose_.target, pose_.up); }

glm::mat4 Camera::projection_matrix(float near_plane, float far_plane) const {
  assert(near_plane > 0.0f && far_plane > near_plane);
  const float aspect = static_cast<float>(pose_.width) / static_cast<float>(pose_.height);
  return glm::perspective(glm::radians(pose_.vfov_deg), aspect, near_plane, far_plane);
}

}  // namespace envmap
