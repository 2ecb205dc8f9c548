#include "geometry/view_pyramid.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "geometry/vector_util.h"

namespace envmap {
namespace {

constexpr float kMaxHalfAngleDeg = 89.0f;

// The four edge rays of the pyramid, where adjacent side planes meet, pointing forward.
std::array<glm::vec3, 4> edge_rays(const ViewPyramid& v) {
  const glm::vec3 forward = v.inward[0] + v.inward[1] + v.inward[2] + v.inward[3];
  std::array<glm::vec3, 4> rays;
  size_t k = 0;
  for (size_t side : {0u, 1u})
    for (size_t vertical : {2u, 3u}) {
      glm::vec3 r = glm::cross(v.inward[side], v.inward[vertical]);
      if (glm::dot(r, forward) < 0.0f) r = -r;
      rays[k++] = r;
    }
  return rays;
}

}  // namespace

std::optional<ViewPyramid> view_pyramid(const Pose& pose, float margin_deg) {
  const float half_v = glm::radians(pose.vfov_deg * 0.5f);
  const float aspect = static_cast<float>(pose.width) / static_cast<float>(pose.height);
  const float half_h = std::atan(std::tan(half_v) * aspect);
  const float margin = glm::radians(std::fmax(margin_deg, 0.0f));
  const float hv = half_v + margin, hh = half_h + margin;
  if (!(hv < glm::radians(kMaxHalfAngleDeg)) || !(hh < glm::radians(kMaxHalfAngleDeg))) return std::nullopt;

  // The camera basis of scene.h's convention (glm::lookAt): forward, right, up.
  const glm::vec3 f = glm::normalize(pose.target - pose.eye);
  const glm::vec3 r = glm::normalize(glm::cross(f, pose.up));
  const glm::vec3 u = glm::cross(r, f);
  // A side plane contains the camera's other axis and the ray at the half-angle; its inward normal
  // is that ray turned by 90 degrees towards the view axis.
  ViewPyramid v;
  v.apex = pose.eye;
  v.inward[0] = glm::normalize(std::sin(hh) * f + std::cos(hh) * r);  // left
  v.inward[1] = glm::normalize(std::sin(hh) * f - std::cos(hh) * r);  // right
  v.inward[2] = glm::normalize(std::sin(hv) * f + std::cos(hv) * u);  // bottom
  v.inward[3] = glm::normalize(std::sin(hv) * f - std::cos(hv) * u);  // top
  return v;
}

bool contains(const ViewPyramid& outer, const ViewPyramid& inner) {
  if (outer.apex != inner.apex) return false;
  for (const glm::vec3& ray : edge_rays(inner))
    for (const glm::vec3& n : outer.inward)
      if (glm::dot(n, ray) < 0.0f) return false;
  return true;
}

Status validate_view_pyramid(const ViewPyramid& v) {
  if (!finite(v.apex)) return Error{"view pyramid: apex is not finite"};
  for (const glm::vec3& n : v.inward)
    if (!finite(n) || std::fabs(glm::dot(n, n) - 1.0f) > 1e-3f)
      return Error{"view pyramid: plane normals must be unit length"};
  for (const glm::vec3& ray : edge_rays(v))
    for (const glm::vec3& n : v.inward)
      if (glm::dot(n, ray) < -1e-4f * glm::length(ray) || !(glm::dot(ray, ray) > 0.0f))
        return Error{"view pyramid: the planes do not bound a cone"};
  return ok_status();
}

}  // namespace envmap
