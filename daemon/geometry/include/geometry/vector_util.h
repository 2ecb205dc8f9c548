// Small vector helpers that guard against the inputs that produce NaN and Inf.
#pragma once

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace envmap {

template <class T>
bool finite(const glm::vec<3, T>& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Normalises v into out; false for a zero or non-finite v. Scales by the largest component first,
// so vectors far below sqrt(FLT_MIN) or above sqrt(FLT_MAX) still normalise instead of dividing
// by an underflowed or overflowed length.
template <class T>
bool safe_normalize(const glm::vec<3, T>& v, glm::vec<3, T>& out) {
  const T m = std::fmax(std::fabs(v.x), std::fmax(std::fabs(v.y), std::fabs(v.z)));
  if (!(m > T(0)) || !std::isfinite(m)) return false;
  const glm::vec<3, T> s = v / m;
  out = s / std::sqrt(glm::dot(s, s));
  return true;
}

}  // namespace envmap
