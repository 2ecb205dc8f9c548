// Internal to the UV generator: how a triangle splits on the edges that split, shared by subdivision
// (uv_emitter.cpp) and refinement (uv_refine.cpp). Edge e joins corners e and e + 1; m[e] is its
// midpoint, used only where split[e]. Three splits give the four-way split; one or two are rotated
// into a canonical pattern (one split on edge 0, or two splits with edge 2 whole), so the
// sub-triangles keep the triangle's winding and meet each split edge's two halves exactly.
#pragma once

#include <array>
#include <cstddef>

namespace envmap::uv_detail {

template <class V, class Push>
void split_triangle(const std::array<V, 3>& c, const std::array<V, 3>& m, const std::array<bool, 3>& split, Push push) {
  const int splits = int{split[0]} + int{split[1]} + int{split[2]};
  if (splits == 3) {
    push(c[0], m[0], m[2]);
    push(m[0], c[1], m[1]);
    push(m[2], m[1], c[2]);
    push(m[0], m[1], m[2]);
    return;
  }
  size_t r = 0;
  if (splits == 1)
    while (!split[r]) ++r;
  else
    while (split[(r + 2) % 3]) ++r;
  auto C = [&](size_t k) -> const V& { return c[(k + r) % 3]; };
  auto M = [&](size_t k) -> const V& { return m[(k + r) % 3]; };
  if (splits == 1) {
    push(C(0), M(0), C(2));
    push(M(0), C(1), C(2));
  } else {
    push(M(0), C(1), M(1));
    push(C(0), M(0), M(1));
    push(C(0), M(1), C(2));
  }
}

}  // namespace envmap::uv_detail
