// Small vector helpers that guard against the inputs that produce NaN and Inf.
#pragma once

#include <cmath>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace envmap {

template <class T>
bool finite(const glm::vec<3, T>& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// The slow path of safe_normalize, out of line so that the fast path inlines into hot loops.
template <class T>
[[gnu::noinline]] bool safe_normalize_scaled(const glm::vec<3, T>& v, glm::vec<3, T>& out) {
  // Plain comparisons, not std::fmax: they compile to max instructions instead of libm calls.
  const T ax = std::fabs(v.x), ay = std::fabs(v.y), az = std::fabs(v.z);
  const T m = ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az);
  if (!(m > T(0)) || !std::isfinite(m)) return false;
  const glm::vec<3, T> s = v / m;
  out = s / std::sqrt(glm::dot(s, s));
  return true;
}

// Normalises v into out; false for a zero or non-finite v. Scales by the largest component first,
// so vectors far below sqrt(FLT_MIN) or above sqrt(FLT_MAX) still normalise instead of dividing
// by an underflowed or overflowed length.
template <class T>
inline bool safe_normalize(const glm::vec<3, T>& v, glm::vec<3, T>& out) {
  // Fast path: a squared length comfortably inside the normal range (the hot loop's case).
  const T len2 = glm::dot(v, v);
  if (len2 > std::numeric_limits<T>::min() * T(16) && len2 < std::numeric_limits<T>::max() / T(16)) [[likely]] {
    out = v * (T(1) / std::sqrt(len2));
    return true;
  }
  return safe_normalize_scaled(v, out);
}

}  // namespace envmap
