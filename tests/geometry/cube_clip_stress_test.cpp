// Numerical stress for the cube clipper: random and adversarial triangles of directions — on face
// edges and cube corners, along boundary planes, slivers, repeated directions, non-unit lengths —
// at position scales from 1e-6 to 1e6. Runs ENVMAP_STRESS_TRIANGLES triangles (default 100000;
// `scripts/dev stress` runs 10^6). Every triangle is clipped in float and in double, and so is a
// neighbour that shares one of its edges.
//
// Tolerances (float clipping of (nearly) unit directions pairwise within 90 degrees, the clipper's
// precondition, which the generator guarantees):
//   - a piece point's (s, t), from the exact direction at its barycentric weights, lies within
//     kStTolerance of its face's [0, 1]^2 (1e-5 of a face: 0.005 texel at 512);
//   - piece areas sum to the triangle's: in barycentric space within 1e-5 always, and from the
//     points' own float positions within 1e-5 relative for triangles shaped no worse than 1:8
//     (kWellShaped; for slivers float positions cannot carry that precision);
//   - no point of the triangle lies strictly inside two pieces;
//   - the float direction at a piece point agrees with the double one at the same weights within
//     kFloatVsDouble in (s, t);
//   - the float and double clips give the same per-face areas within 1e-5 of the triangle, where the
//     triangle of directions is shaped no worse than 1:8 (for slivers the shares are ill-conditioned);
//   - boundary points on the shared edge are bit-identical in both triangles, each way.
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "clip_checks.h"
#include "geometry/cube_clip.h"

namespace envmap {
namespace {

using test::bary_area_fraction;
using test::raw_st;

constexpr double kStTolerance = 1e-5;
constexpr double kAreaTolerance = 1e-5;
constexpr double kFloatVsDouble = 2e-5;
// Float positions carry rounding of their own (relative to the triangle's offset from the origin),
// so the position-space area check applies to triangles shaped no worse than about 1:8.
constexpr double kWellShaped = 0.2;

size_t stress_count() {
  if (const char* env = std::getenv("ENVMAP_STRESS_TRIANGLES")) return std::strtoull(env, nullptr, 10);
  return 100000;
}

class CaseMaker {
 public:
  explicit CaseMaker(uint32_t seed) : rng_(seed) {}

  // Directions for one triangle of the given category, pairwise within 90 degrees.
  std::array<glm::vec3, 3> directions(int category) {
    for (;;) {
      std::array<glm::vec3, 3> d = raw_directions(category);
      if (glm::dot(d[0], d[1]) >= 0.0f && glm::dot(d[1], d[2]) >= 0.0f && glm::dot(d[2], d[0]) >= 0.0f) return d;
    }
  }

  glm::vec3 near(const glm::vec3& c) { return c + spread() * glm::length(c) * gauss3(); }

  std::array<glm::vec3, 3> positions(bool sliver) {
    const float scale = std::pow(10.0f, uniform(-6.0f, 6.0f));
    const glm::vec3 offset = gauss3() * scale * uniform(0.0f, 4.0f);
    const glm::vec3 a = gauss3() * scale, b = gauss3() * scale;
    glm::vec3 c = gauss3() * scale;
    if (sliver) c = a + (b - a) * uniform(0.0f, 1.0f) + gauss3() * scale * 1e-4f;
    return {offset + a, offset + b, offset + c};
  }

  float uniform(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng_); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }

 private:
  glm::vec3 gauss3() { return {g_(rng_), g_(rng_), g_(rng_)}; }
  glm::vec3 unit() { return glm::normalize(gauss3()); }
  float spread() { return std::pow(10.0f, uniform(-6.0f, -0.2f)); }
  float sign() { return pick(2) ? 1.0f : -1.0f; }

  // Puts v exactly on a boundary plane between two of its axes: |v[a]| = |v[b]|.
  glm::vec3 on_face_edge(glm::vec3 v) {
    const int a = pick(3), b = (a + 1 + pick(2)) % 3;
    v[b] = std::copysign(std::fabs(v[a]), v[b]);
    return v;
  }
  glm::vec3 cube_corner() { return glm::vec3(sign(), sign(), sign()) * uniform(0.5f, 2.0f); }

  std::array<glm::vec3, 3> raw_directions(int category) {
    const glm::vec3 c = unit();
    switch (category) {
      case 0:  // random, spread from 1e-6 to wide
        return {near(c), near(c), near(c)};
      case 1: {  // one or two corners exactly on a face edge
        const glm::vec3 e = on_face_edge(c);
        return {e, pick(2) ? on_face_edge(near(e)) : near(e), near(e)};
      }
      case 2: {  // a corner exactly on a cube corner direction
        const glm::vec3 k = cube_corner();
        return {k, near(k), near(k)};
      }
      case 3: {  // an edge lying in a boundary plane
        glm::vec3 a = on_face_edge(c);
        const int ax = std::fabs(a.x) == std::fabs(a.y) ? 0 : (std::fabs(a.x) == std::fabs(a.z) ? 0 : 1);
        glm::vec3 b = a;
        b[(ax + 2) % 3] += spread();  // moves along the plane (changes only the third axis)
        return {a, b, near(a)};
      }
      case 4: {  // directions nearly collinear: a sliver in direction space
        const glm::vec3 v = gauss3() * spread();
        return {c, c + v, c + 2.0f * v + gauss3() * 1e-7f};
      }
      case 5: {  // unit directions with 10x float normalisation noise in their lengths
        std::array<glm::vec3, 3> d = {glm::normalize(near(c)), glm::normalize(near(c)), glm::normalize(near(c))};
        for (glm::vec3& x : d) x *= uniform(1.0f - 1e-6f, 1.0f + 1e-6f);
        return d;
      }
      case 6: {  // repeated directions
        const glm::vec3 a = near(c);
        return {a, a, pick(2) ? a : near(a)};
      }
      default: {  // exactly axis-aligned or on a face centre
        glm::vec3 a(0.0f);
        a[pick(3)] = sign();
        return {a, near(a), near(a)};
      }
    }
  }

  std::mt19937 rng_;
  std::normal_distribution<float> g_;
};

struct Worst {
  double st_outside = 0, bary_area = 0, position_area = 0, float_vs_double = 0, face_area = 0;
  size_t triangles = 0, pieces = 0, multi_face = 0;
};

std::array<ClipCorner<double>, 3> promote(const std::array<ClipCorner<float>, 3>& c) {
  std::array<ClipCorner<double>, 3> d;
  for (size_t i = 0; i < 3; ++i)
    d[i] = {glm::dvec3(c[i].position), glm::dvec3(c[i].normal), glm::dvec3(c[i].direction)};
  return d;
}

double quality(const std::array<glm::dvec3, 3>& p) {  // 1 for equilateral, 0 for a sliver
  const double a = test::area(p[0], p[1], p[2]);
  const double l =
      glm::dot(p[1] - p[0], p[1] - p[0]) + glm::dot(p[2] - p[1], p[2] - p[1]) + glm::dot(p[0] - p[2], p[0] - p[2]);
  return l > 0 ? 4.0 * std::sqrt(3.0) * a / l : 0.0;
}

// All checks on one triangle; returns false after the first failure (reported by gtest).
bool check_triangle(const std::array<ClipCorner<float>, 3>& corners, CaseMaker& maker, Worst& worst) {
  ClipResult<float> f;
  ClipResult<double> d;
  const std::array<ClipCorner<double>, 3> dc = promote(corners);
  clip_triangle(corners, f);
  clip_triangle(dc, d);
  ++worst.triangles;
  worst.pieces += static_cast<size_t>(f.piece_count);
  if (f.piece_count > 1) ++worst.multi_face;

  std::array<double, 6> face_area_f{}, face_area_d{};
  double sum_bary = 0, sum_pos = 0;
  for (int i = 0; i < f.piece_count; ++i) {
    const ClipPiece<float>& piece = f.pieces[static_cast<size_t>(i)];
    if (!test::piece_is_finite(piece)) {
      ADD_FAILURE() << "non-finite piece point";
      return false;
    }
    for (int k = 0; k < piece.count; ++k) {
      const ClipPoint<float>& p = piece.points[static_cast<size_t>(k)];
      const glm::dvec3 w(p.bary);
      // Cube-corner points carry their direction snapped onto the corner line (their weights can be
      // ill-conditioned there, their direction is not): check that direction itself.
      const glm::dvec3 exact = p.on_cube_corner ? glm::dvec3(p.direction)
                                                : w.x * dc[0].direction + w.y * dc[1].direction + w.z * dc[2].direction;
      const glm::dvec2 st = raw_st(piece.face, exact);
      const double outside = std::max({-st.x, -st.y, st.x - 1.0, st.y - 1.0, 0.0});
      worst.st_outside = std::max(worst.st_outside, outside);
      if (outside > kStTolerance) {
        ADD_FAILURE() << "piece point outside face " << face_name(piece.face) << " by " << outside;
        return false;
      }
      const double diff = glm::length(raw_st(piece.face, glm::dvec3(p.direction)) - st);
      worst.float_vs_double = std::max(worst.float_vs_double, diff);
      if (diff > kFloatVsDouble) {
        ADD_FAILURE() << "float direction differs from double by " << diff << " in (s, t)";
        return false;
      }
    }
    const double frac = bary_area_fraction(piece);
    sum_bary += frac;
    face_area_f[static_cast<size_t>(face_index(piece.face))] += frac;
    sum_pos += test::position_area(piece);
  }
  for (int i = 0; i < d.piece_count; ++i)
    face_area_d[static_cast<size_t>(face_index(d.pieces[static_cast<size_t>(i)].face))] +=
        bary_area_fraction(d.pieces[static_cast<size_t>(i)]);

  worst.bary_area = std::max(worst.bary_area, std::abs(sum_bary - 1.0));
  if (std::abs(sum_bary - 1.0) > kAreaTolerance) {
    ADD_FAILURE() << "pieces cover " << sum_bary << " of the triangle";
    return false;
  }
  const std::array<glm::dvec3, 3> P = {dc[0].position, dc[1].position, dc[2].position};
  const double tri_area = test::area(P[0], P[1], P[2]);
  if (quality(P) > kWellShaped && tri_area > 0) {
    const double rel = std::abs(sum_pos - tri_area) / tri_area;
    worst.position_area = std::max(worst.position_area, rel);
    if (rel > kAreaTolerance) {
      ADD_FAILURE() << "piece areas " << sum_pos << " vs triangle " << tri_area;
      return false;
    }
  }
  // Where a face boundary cuts a sliver of directions lengthwise, its position across the sliver —
  // and so each face's share of the area — is ill-conditioned however it is computed (the
  // directions themselves are not: see the (s, t) checks above). Compare shares on well-shaped ones.
  const std::array<glm::dvec3, 3> D = {dc[0].direction, dc[1].direction, dc[2].direction};
  for (size_t k = 0; k < 6 && quality(D) > kWellShaped; ++k) {
    const double diff = std::abs(face_area_f[k] - face_area_d[k]);
    worst.face_area = std::max(worst.face_area, diff);
    if (diff > kAreaTolerance) {
      ADD_FAILURE() << "face " << k << " area float " << face_area_f[k] << " double " << face_area_d[k];
      return false;
    }
  }
  // No overlap: random interior points lie strictly inside at most one piece.
  for (int s = 0; s < 2; ++s) {
    double a = maker.uniform(0.0f, 1.0f), b = maker.uniform(0.0f, 1.0f);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const glm::dvec3 w(1 - a - b, a, b);
    int inside = 0;
    for (int i = 0; i < f.piece_count; ++i)
      inside += test::strictly_inside(f.pieces[static_cast<size_t>(i)], w, 1e-6) ? 1 : 0;
    if (inside > 1) {
      ADD_FAILURE() << "a point lies inside " << inside << " pieces";
      return false;
    }
  }
  return true;
}

// Points on edge (0, 1): the clip points there, and with `with_corners` the two corners as well (a
// clip point may coincide with a corner).
std::vector<glm::vec3> shared_edge_points(const ClipResult<float>& r, bool with_corners) {
  std::vector<glm::vec3> pts;
  for (int i = 0; i < r.piece_count; ++i)
    for (int k = 0; k < r.pieces[static_cast<size_t>(i)].count; ++k) {
      const ClipPoint<float>& p = r.pieces[static_cast<size_t>(i)].points[static_cast<size_t>(k)];
      if ((p.corner < 0 || with_corners) && p.bary[2] == 0.0f) pts.push_back(p.position);
    }
  return pts;
}

TEST(CubeClipStress, RandomAndAdversarialTriangles) {
  const size_t n = stress_count();
  CaseMaker maker(20261213);
  Worst worst;
  size_t shared_points = 0;
  for (size_t i = 0; worst.triangles < n; ++i) {
    const int category = static_cast<int>(i % 8);
    const std::array<glm::vec3, 3> dir = maker.directions(category);
    const std::array<glm::vec3, 3> pos = maker.positions(i % 5 == 0);
    std::array<ClipCorner<float>, 3> tri;
    for (size_t k = 0; k < 3; ++k) tri[k] = {pos[k], glm::vec3(0, 0, 1), dir[k]};
    ASSERT_TRUE(check_triangle(tri, maker, worst)) << "case " << i << " category " << category;

    // The neighbour across edge (0, 1), wound the other way, with a new third corner.
    std::array<ClipCorner<float>, 3> other = {tri[1], tri[0], tri[2]};
    for (int attempt = 0; attempt < 20; ++attempt) {
      other[2].direction = maker.near(dir[0] + dir[1]);
      if (glm::dot(other[2].direction, dir[0]) >= 0.0f && glm::dot(other[2].direction, dir[1]) >= 0.0f) break;
      other[2].direction = dir[2];
    }
    other[2].position = pos[0] + pos[1] - pos[2];
    ASSERT_TRUE(check_triangle(other, maker, worst)) << "neighbour of case " << i;
    ClipResult<float> a, b;
    clip_triangle(tri, a);
    clip_triangle(other, b);
    // Both ways: a point either side has alone is a T-junction (uv_watertight.h checks whole buffers).
    for (const auto& [from, to] : {std::pair{&a, &b}, std::pair{&b, &a}}) {
      const std::vector<glm::vec3> pa = shared_edge_points(*from, false), pb = shared_edge_points(*to, true);
      for (const glm::vec3& p : pa) {
        bool found = false;
        for (const glm::vec3& q : pb) found = found || std::memcmp(&p, &q, sizeof p) == 0;
        ASSERT_TRUE(found) << "case " << i << ": boundary point (" << p.x << ", " << p.y << ", " << p.z
                           << ") on the shared edge is missing from the " << (from == &a ? "neighbour" : "triangle");
        ++shared_points;
      }
    }
  }
  std::printf("triangles %zu, pieces %zu, multi-face %zu, shared boundary points %zu\n", worst.triangles, worst.pieces,
              worst.multi_face, shared_points);
  std::printf(
      "worst: st outside face %.3g, bary area %.3g, position area (rel) %.3g, float vs double st %.3g, "
      "face area %.3g\n",
      worst.st_outside, worst.bary_area, worst.position_area, worst.float_vs_double, worst.face_area);
  RecordProperty("triangles", std::to_string(worst.triangles));
  EXPECT_GT(worst.multi_face, worst.triangles / 10) << "the cases should exercise clipping, not only the fast path";
}

}  // namespace
}  // namespace envmap
