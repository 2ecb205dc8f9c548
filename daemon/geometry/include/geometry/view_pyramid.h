// View-frustum culling for the UV generator: the region a perspective view can see, as the four side
// planes of its pyramid through the eye. There is no near or far plane: with half-angles below 90
// degrees the four sides alone bound a cone in front of the eye, and a triangle culled against
// them is invisible at any depth range.
//
// A triangle is culled when all three of its corners are strictly outside one plane (the standard
// conservative test: such a triangle cannot reach the pyramid, which is convex). The renderer culls
// against a pyramid widened by a margin, so that the UV buffer it caches stays valid while the view
// turns by less than the margin (contains()).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/scene.h"

namespace envmap {

struct ViewPyramid {
  glm::vec3 apex{0.0f};
  // Unit normals of the side planes pointing into the pyramid: left, right, bottom, top.
  std::array<glm::vec3, 4> inward{};
  friend bool operator==(const ViewPyramid&, const ViewPyramid&) = default;
};

// The pyramid `pose` sees, each half-angle (vertical, and the horizontal one of its aspect) grown by
// margin_deg >= 0. nullopt when a widened half-angle reaches 89 degrees: such a view sees nearly a
// half-space and culling would buy nothing. The pose must validate (validate_pose).
std::optional<ViewPyramid> view_pyramid(const Pose& pose, float margin_deg);

// Whether everything `inner` sees, `outer` sees too: the same apex, and inner's four edge rays
// inside (or on) all of outer's planes.
bool contains(const ViewPyramid& outer, const ViewPyramid& inner);

// Finite apex, unit-length normals, and a non-empty cone (its edge rays point forward).
Status validate_view_pyramid(const ViewPyramid& pyramid);

// Bit i set when p is strictly outside plane i (inward[i]).
inline uint8_t outside_planes(const ViewPyramid& v, const glm::vec3& p) {
  const glm::vec3 d = p - v.apex;
  uint8_t code = 0;
  for (int i = 0; i < 4; ++i) {
    const glm::vec3& n = v.inward[static_cast<size_t>(i)];
    if (n.x * d.x + n.y * d.y + n.z * d.z < 0.0f) code = static_cast<uint8_t>(code | (1u << i));
  }
  return code;
}

}  // namespace envmap
