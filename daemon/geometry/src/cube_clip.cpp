#include "geometry/cube_clip.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <new>
#include <type_traits>
#include <utility>

#include <glm/geometric.hpp>

namespace envmap {
namespace {

// ---- The six planes through the origin that bound the face cones ------------------------------
// Plane p pairs axes kPairAxes[p / 2] and is d(r) = r[a] - r[b] (p even) or r[a] + r[b] (p odd):
// x = +-y, x = +-z, y = +-z. Every loop over planes, and every plane mask bit, counts to kPlaneCount.
constexpr int kPairCount = 3;
constexpr int kPairAxes[kPairCount][2] = {{0, 1}, {0, 2}, {1, 2}};
constexpr int kPlaneCount = 2 * kPairCount;
static_assert(kPlaneCount <= 16, "plane masks are 16 bits");

template <class T>
T plane_value(int p, const glm::vec<3, T>& r) {
  const int a = kPairAxes[p / 2][0], b = kPairAxes[p / 2][1];
  return (p % 2 == 0) ? r[a] - r[b] : r[a] + r[b];
}

// One half-space of a face cone: orientation * d_plane(r) >= 0 (inclusive) or > 0 (exclusive).
struct HalfSpace {
  int8_t plane;
  int8_t orientation;  // +1 or -1; negation is exact, so both faces of a plane agree on its sign
  bool inclusive;      // closed on the side of the face that wins a tie (x over y over z)
};

constexpr int plane_index(int a, int b, bool plus) {
  const int lo = a < b ? a : b, hi = a < b ? b : a;
  const int pair = (lo == 0 && hi == 1) ? 0 : (lo == 0 ? 1 : 2);
  return pair * 2 + (plus ? 1 : 0);
}

// Face (axis a, sign s): for each other axis b, s*r[a] - r[b] >= 0 and s*r[a] + r[b] >= 0.
constexpr std::array<HalfSpace, 4> face_half_spaces(CubeFace f) {
  const int a = face_axis(f);
  const int s = face_is_positive(f) ? 1 : -1;
  std::array<HalfSpace, 4> out{};
  int n = 0;
  for (int b = 0; b < 3; ++b) {
    if (b == a) continue;
    const bool inclusive = a < b;
    for (int sign_b : {-1, 1}) {
      // s*r[a] + sign_b*r[b], written as orientation * (r[lo] +/- r[hi]).
      const int ca = s, cb = sign_b;  // coefficients on r[a], r[b]
      const int c_lo = a < b ? ca : cb, c_hi = a < b ? cb : ca;
      const bool plus = c_lo == c_hi;
      const int orientation = c_lo;  // d = r[lo] +/- r[hi]; c_lo*d reproduces both coefficients
      out[static_cast<size_t>(n++)] =
          HalfSpace{static_cast<int8_t>(plane_index(a, b, plus)), static_cast<int8_t>(orientation), inclusive};
    }
  }
  return out;
}

constexpr std::array<std::array<HalfSpace, 4>, 6> kFaceHalfSpaces = {
    face_half_spaces(CubeFace::PosX), face_half_spaces(CubeFace::NegX), face_half_spaces(CubeFace::PosY),
    face_half_spaces(CubeFace::NegY), face_half_spaces(CubeFace::PosZ), face_half_spaces(CubeFace::NegZ)};

template <class T>
bool inside(const HalfSpace& h, T d) {
  const T v = T(h.orientation) * d;
  return h.inclusive ? v >= T(0) : v > T(0);
}

// ---- Polygon vertices during Sutherland-Hodgman clipping --------------------------------------
enum class Kind : uint8_t { Corner, Edge, Interior };

template <class T>
struct Vert {
  Kind kind = Kind::Corner;
  int8_t corner = -1;            // Corner: which one
  int8_t first = 0, second = 0;  // Edge: canonical ends (corner indices)
  T s = T(1), t = T(0);          // Edge: weights of `first` and `second` (s + t = 1 up to rounding)
  glm::vec<3, T> bary{T(0)};
  uint8_t edge_mask = 0;      // triangle edges it lies on (edge e joins corners e and e+1)
  uint16_t plane_mask = 0;    // planes it lies on exactly, by construction
  glm::ivec3 cube_corner{0};  // non-zero: the point is on this cube-corner line (components +-1)
};

// Uninitialised storage, filled by push() alone: constructing nine vertices for each of a clip's up
// to 24 steps (four half-spaces, six faces), and copying the polygon between steps, cost more than
// the clipping itself.
template <class T>
struct Polygon {
  static_assert(std::is_trivially_copyable_v<Vert<T>> && std::is_trivially_destructible_v<Vert<T>>);
  int count = 0;
  alignas(Vert<T>) unsigned char storage[sizeof(Vert<T>) * kMaxPiecePoints];
  const Vert<T>& operator[](int i) const { return std::launder(reinterpret_cast<const Vert<T>*>(storage))[i]; }
  void push(const Vert<T>& x) {
    assert(count < kMaxPiecePoints);
    if (count < kMaxPiecePoints) new (storage + sizeof(Vert<T>) * static_cast<size_t>(count++)) Vert<T>(x);
  }
};

// Lexicographic order on a corner's data: the canonical direction of an edge, the same in both
// triangles that share it whatever their local corner numbering or winding.
template <class T>
bool precedes(const ClipCorner<T>& a, const ClipCorner<T>& b) {
  const std::array<const glm::vec<3, T>*, 3> fa = {&a.position, &a.normal, &a.direction};
  const std::array<const glm::vec<3, T>*, 3> fb = {&b.position, &b.normal, &b.direction};
  for (size_t k = 0; k < 3; ++k)
    for (int i = 0; i < 3; ++i) {
      if ((*fa[k])[i] < (*fb[k])[i]) return true;
      if ((*fb[k])[i] < (*fa[k])[i]) return false;
    }
  return false;
}

template <class T>
class TriangleClipper {
 public:
  explicit TriangleClipper(const std::array<ClipCorner<T>, 3>& c) : c_(c) {
    for (int p = 0; p < kPlaneCount; ++p)
      for (int k = 0; k < 3; ++k) d_[p][k] = plane_value(p, c_[static_cast<size_t>(k)].direction);
    for (int e = 0; e < 3; ++e)
      for (int p = 0; p < kPlaneCount; ++p)
        if (d_[p][e] == T(0) && d_[p][(e + 1) % 3] == T(0))
          edge_in_plane_[e] = static_cast<uint16_t>(edge_in_plane_[e] | (1u << p));
    for (int e = 0; e < 3; ++e) find_corner_crossings(e);
  }

  void run(ClipResult<T>& out) {
    out.piece_count = 0;
    for (CubeFace f : kAllCubeFaces) {
      if (rejects(f)) continue;
      Polygon<T> a, b;
      Polygon<T>* poly = &a;
      Polygon<T>* next = &b;
      initial_triangle(*poly);
      for (const HalfSpace& h : kFaceHalfSpaces[static_cast<size_t>(face_index(f))]) {
        clip(*poly, h, *next);
        std::swap(poly, next);
        if (poly->count == 0) break;
      }
      emit(f, *poly, out);
    }
  }

 private:
  // A face is skipped when all three corners fail one of its half-spaces (the half-space is convex).
  bool rejects(CubeFace f) const {
    for (const HalfSpace& h : kFaceHalfSpaces[static_cast<size_t>(face_index(f))]) {
      bool any_inside = false;
      for (int k = 0; k < 3; ++k) any_inside = any_inside || inside(h, d_[h.plane][k]);
      if (!any_inside) return true;
    }
    return false;
  }

  Vert<T> corner_vert(int k) const {
    Vert<T> v;
    v.kind = Kind::Corner;
    v.corner = static_cast<int8_t>(k);
    v.bary[k] = T(1);
    v.edge_mask = static_cast<uint8_t>((1u << k) | (1u << ((k + 2) % 3)));
    for (int p = 0; p < kPlaneCount; ++p)
      if (d_[p][k] == T(0)) v.plane_mask = static_cast<uint16_t>(v.plane_mask | (1u << p));
    return v;
  }

  void initial_triangle(Polygon<T>& poly) const {
    poly.count = 0;
    for (int k = 0; k < 3; ++k) poly.push(corner_vert(k));
  }

  // A point whose weight on corner k is exactly zero lies on the edge opposite k.
  static uint8_t edges_from_weights(const glm::vec<3, T>& w) {
    uint8_t m = 0;
    for (int k = 0; k < 3; ++k)
      if (w[k] == T(0)) m = static_cast<uint8_t>(m | (1u << ((k + 1) % 3)));
    return m;
  }

  T plane_at(const Vert<T>& v, int p) const {
    if (v.plane_mask & (1u << p)) return T(0);
    return v.bary[0] * d_[p][0] + v.bary[1] * d_[p][1] + v.bary[2] * d_[p][2];
  }

  void clip(const Polygon<T>& in, const HalfSpace& h, Polygon<T>& out) const {
    out.count = 0;
    for (int i = 0; i < in.count; ++i) {
      const Vert<T>& P = in[i];
      const Vert<T>& Q = in[(i + 1) % in.count];
      const T dP = plane_at(P, h.plane), dQ = plane_at(Q, h.plane);
      const bool inP = inside(h, dP), inQ = inside(h, dQ);
      if (inP) out.push(P);
      if (inP != inQ) out.push(intersect(P, Q, dP, dQ, h.plane));
    }
  }

  // The point where the polygon edge P->Q crosses plane p, by the formula its support line dictates.
  Vert<T> intersect(const Vert<T>& P, const Vert<T>& Q, T dP, T dQ, int p) const {
    if (const uint8_t edges = P.edge_mask & Q.edge_mask) return edge_point(lowest_bit(edges), p);
    const uint16_t planes = static_cast<uint16_t>(P.plane_mask & Q.plane_mask & ~(1u << p));
    if (planes && (lowest_bit(planes) / 2) != p / 2) {
      Vert<T> v;
      if (corner_point(lowest_bit(planes), p, v)) return v;
      v = chord_point(P, Q, dP, dQ, p);
      corner_line(lowest_bit(planes), p, v.cube_corner);
      v.plane_mask = static_cast<uint16_t>(v.plane_mask | mask_of(corner_planes(v.cube_corner)));
      return v;
    }
    return chord_point(P, Q, dP, dQ, p);
  }

  // The cube-corner line where planes p1 and p2 meet (components +-1, x = +1), if they do: planes of
  // the same axis pair meet on a coordinate axis instead.
  static bool corner_line(int p1, int p2, glm::ivec3& c) {
    const glm::ivec3 n1 = plane_normal(p1), n2 = plane_normal(p2);
    c = glm::ivec3(n1.y * n2.z - n1.z * n2.y, n1.z * n2.x - n1.x * n2.z, n1.x * n2.y - n1.y * n2.x);
    if (c.x == 0 || c.y == 0 || c.z == 0) return false;
    if (c.x < 0) c = -c;
    return true;
  }

  // The three planes through a corner line, in the canonical order: (x,y), (x,z), (y,z).
  static std::array<int, 3> corner_planes(const glm::ivec3& c) {
    return {0 + (c.y > 0 ? 0 : 1), 2 + (c.z > 0 ? 0 : 1), 4 + ((c.y > 0) == (c.z > 0) ? 0 : 1)};
  }

  static uint16_t mask_of(const std::array<int, 3>& planes) {
    return static_cast<uint16_t>((1u << planes[0]) | (1u << planes[1]) | (1u << planes[2]));
  }

  // The four cube-corner lines (x = +1): index 2 * (y < 0) + (z < 0).
  static glm::ivec3 corner_of(int line) { return {1, (line & 2) ? -1 : 1, (line & 1) ? -1 : 1}; }
  static int line_of(const glm::ivec3& c) { return 2 * (c.y * c.x < 0 ? 1 : 0) + (c.z * c.x < 0 ? 1 : 0); }

  // Where a cube-corner line passes through an edge (or within rounding of it), its three planes
  // cross the edge at three points a few ulps apart, each computed from its own plane, in an order
  // rounding picks: the two triangles of the edge then build different, overlapping slivers there,
  // and one of them may solve the corner point just outside itself. So such a crossing is one point:
  // when two or more of a corner's planes cross the edge within rounding of each other (measured in
  // direction space, from the edge's own data only, so both triangles decide alike), every one of
  // them cuts the edge at the crossing of the lowest, and that point lies on all three planes.
  void find_corner_crossings(int e) {
    const int i = e, j = (e + 1) % 3;
    const bool i_first = !precedes(c_[static_cast<size_t>(j)], c_[static_cast<size_t>(i)]);
    const int a = i_first ? i : j, b = i_first ? j : i;
    const glm::vec<3, T> span = c_[static_cast<size_t>(b)].direction - c_[static_cast<size_t>(a)].direction;
    // 32 ulps in direction space, but at most 64 ulps of the edge: on an edge short in direction
    // space, merging crossings further apart would move a face's share of the triangle visibly.
    const T eps = std::numeric_limits<T>::epsilon();
    const T tolerance = std::min(T(32) * eps / std::max(glm::length(span), eps), T(64) * eps);
    for (int line = 0; line < 4; ++line) {
      const std::array<int, 3> planes = corner_planes(corner_of(line));
      corner_crossing_[e][line] = -1;
      if (edge_in_plane_[e] & mask_of(planes)) continue;  // canonical_crossing_plane's case
      T lo = T(2), hi = T(-1);
      int first = -1, crossing = 0;
      for (int q : planes) {
        const T da = d_[q][a], db = d_[q][b];
        if (!((da <= T(0) && db >= T(0)) || (da >= T(0) && db <= T(0)))) continue;
        const T t = da / (da - db);
        lo = std::min(lo, t);
        hi = std::max(hi, t);
        if (first < 0) first = q;
        ++crossing;
      }
      // Not near an end: there the corner line passes (nearly) through a triangle corner, which the
      // corner's other edge, and so another neighbour, must see the same way; corners are exact.
      if (crossing >= 2 && hi - lo <= tolerance && lo > tolerance && hi < T(1) - tolerance)
        corner_crossing_[e][line] = static_cast<int8_t>(first);
    }
  }

  // The corner line whose clustered crossing of edge e plane p belongs to, or -1.
  int corner_crossing_line(int e, int p) const {
    for (int line = 0; line < 4; ++line)
      if (corner_crossing_[e][line] >= 0)
        for (int q : corner_planes(corner_of(line)))
          if (q == p) return line;
    return -1;
  }

  // An edge lying in one boundary plane meets the planes of the other pairs where a cube-corner line
  // crosses it: two or three planes cross it at one point. That point is computed once, from the
  // lowest plane of the corner that does not contain the edge, whichever plane asked for it.
  int canonical_crossing_plane(int e, int p, uint16_t& corner_mask) const {
    corner_mask = 0;
    const uint16_t in_plane = edge_in_plane_[e];
    for (int l = 0; l < kPlaneCount; ++l) {
      glm::ivec3 c;
      if (!(in_plane & (1u << l)) || !corner_line(l, p, c)) continue;
      const std::array<int, 3> planes = corner_planes(c);
      corner_mask = mask_of(planes);
      for (int q : planes)
        if (!(in_plane & (1u << q))) return q;
    }
    return p;
  }

  Vert<T> edge_point(int e, int requested_plane) const {
    uint16_t corner_mask = 0;
    int p = canonical_crossing_plane(e, requested_plane, corner_mask);
    const int line = corner_crossing_line(e, requested_plane);
    if (line >= 0) {
      p = corner_crossing_[e][line];
      corner_mask = mask_of(corner_planes(corner_of(line)));
    }
    const int i = e, j = (e + 1) % 3;
    const bool i_first = !precedes(c_[static_cast<size_t>(j)], c_[static_cast<size_t>(i)]);
    const int a = i_first ? i : j, b = i_first ? j : i;
    const T da = d_[p][a], db = d_[p][b];
    const T denom = da - db;
    // Both weights straight from the plane values: 1 - t would lose the small weight's precision
    // near an end, and with it the point's (when the far corner's direction is much longer).
    T t = denom != T(0) ? da / denom : T(0);
    t = std::fmin(std::fmax(t, T(0)), T(1));
    T s = denom != T(0) ? -db / denom : T(1);
    s = std::fmin(std::fmax(s, T(0)), T(1));
    // A crossing at an end is that corner: keeping it a corner keeps both of its edges known, so
    // later cuts along either edge still take the canonical edge formula.
    if (t == T(0) || s == T(0)) {
      Vert<T> c = corner_vert(t == T(0) ? a : b);
      c.plane_mask = static_cast<uint16_t>(c.plane_mask | (1u << p) | (1u << requested_plane) | corner_mask);
      return c;
    }
    Vert<T> v;
    v.kind = Kind::Edge;
    v.first = static_cast<int8_t>(a);
    v.second = static_cast<int8_t>(b);
    v.t = t;
    v.s = s;
    v.bary[a] = s;
    v.bary[b] = t;
    v.edge_mask = static_cast<uint8_t>(1u << e);
    v.plane_mask = static_cast<uint16_t>((1u << p) | (1u << requested_plane) | corner_mask | edge_in_plane_[e]);
    if (line >= 0) v.cube_corner = corner_of(line);
    return v;
  }

  // Two planes of different axis pairs meet on a cube-corner line c (components +-1). Its pierce
  // point is solved from the canonical pair (the (x,y) and (x,z) planes through c), so every face's
  // piece of this triangle gets the same bits.
  bool corner_point(int p1, int p2, Vert<T>& v) const {
    glm::ivec3 c;
    if (!corner_line(p1, p2, c)) return false;
    const std::array<int, 3> planes = corner_planes(c);
    const int pa = planes[0], pb = planes[1];
    // A corner line through an edge (to rounding) meets the triangle at that edge's one crossing.
    for (int e = 0; e < 3; ++e)
      if (const int8_t q = corner_crossing_[e][line_of(c)]; q >= 0) {
        v = edge_point(e, q);
        return true;
      }
    // If an edge lies in one of the corner's planes, the corner line meets the triangle on that edge:
    // it is an edge point, and the triangle across the edge must get the same bits.
    for (int e = 0; e < 3; ++e)
      if (edge_in_plane_[e] & mask_of(planes)) {
        for (int q : planes)
          if (!(edge_in_plane_[e] & (1u << q))) {
            v = edge_point(e, q);
            return true;
          }
      }
    const glm::vec<3, T> A(d_[pa][0], d_[pa][1], d_[pa][2]);
    const glm::vec<3, T> B(d_[pb][0], d_[pb][1], d_[pb][2]);
    glm::vec<3, T> w = glm::cross(A, B);
    const T sum = w.x + w.y + w.z;
    const T scale = std::abs(w.x) + std::abs(w.y) + std::abs(w.z);
    // When the corner line runs nearly parallel to the triangle's plane (corners of very different
    // lengths), the solve amplifies rounding; the caller then cuts its polygon edge instead, which is
    // well conditioned but not shared bit for bit by the other pieces. Unit reflections never get here.
    if (!(std::abs(sum) > scale * T(1e-2))) return false;
    w /= sum;
    v.kind = Kind::Interior;
    v.bary = w;
    v.edge_mask = edges_from_weights(w);
    v.plane_mask = mask_of(planes);
    v.cube_corner = c;
    return true;
  }

  Vert<T> chord_point(const Vert<T>& P, const Vert<T>& Q, T dP, T dQ, int p) const {
    const T denom = dP - dQ;
    const T t = denom != T(0) ? std::fmin(std::fmax(dP / denom, T(0)), T(1)) : T(0);
    const T s = denom != T(0) ? std::fmin(std::fmax(-dQ / denom, T(0)), T(1)) : T(1);
    Vert<T> v;
    v.kind = Kind::Interior;
    v.bary = s * P.bary + t * Q.bary;
    v.edge_mask = static_cast<uint8_t>((P.edge_mask & Q.edge_mask) | edges_from_weights(v.bary));
    v.plane_mask = static_cast<uint16_t>((P.plane_mask & Q.plane_mask) | (1u << p));
    return v;
  }

  static glm::ivec3 plane_normal(int p) {
    glm::ivec3 n(0);
    n[kPairAxes[p / 2][0]] = 1;
    n[kPairAxes[p / 2][1]] = (p % 2 == 0) ? -1 : 1;
    return n;
  }

  static int lowest_bit(unsigned m) { return __builtin_ctz(m); }

  ClipPoint<T> evaluate(const Vert<T>& v) const {
    ClipPoint<T> out;
    out.bary = v.bary;
    switch (v.kind) {
      case Kind::Corner: {
        const ClipCorner<T>& k = c_[static_cast<size_t>(v.corner)];
        out.position = k.position;
        out.normal = k.normal;
        out.direction = k.direction;
        out.corner = v.corner;
        break;
      }
      case Kind::Edge: {
        // s a + t b from the canonical ends: the same bits from either triangle.
        const ClipCorner<T>& a = c_[static_cast<size_t>(v.first)];
        const ClipCorner<T>& b = c_[static_cast<size_t>(v.second)];
        out.position = v.s * a.position + v.t * b.position;
        out.normal = v.s * a.normal + v.t * b.normal;
        out.direction = v.s * a.direction + v.t * b.direction;
        break;
      }
      case Kind::Interior: {
        const glm::vec<3, T>& w = v.bary;
        out.position = w[0] * c_[0].position + w[1] * c_[1].position + w[2] * c_[2].position;
        out.normal = w[0] * c_[0].normal + w[1] * c_[1].normal + w[2] * c_[2].normal;
        out.direction = w[0] * c_[0].direction + w[1] * c_[1].direction + w[2] * c_[2].direction;
        break;
      }
    }
    if (v.cube_corner != glm::ivec3(0)) {
      // A point on a cube-corner line samples the face's corner exactly. Where the line runs nearly
      // parallel to the triangle its barycentric position is ill-conditioned, but its direction is
      // not: project onto the line, so every face's piece gets exactly its corner (s, t).
      const glm::vec<3, T> c(v.cube_corner);
      out.direction = (glm::dot(out.direction, c) / T(3)) * c;
      out.on_cube_corner = true;
    }
    return out;
  }

  void emit(CubeFace f, const Polygon<T>& poly, ClipResult<T>& out) const {
    if (poly.count < 3) return;
    ClipPiece<T>& piece = out.pieces[static_cast<size_t>(out.piece_count)];
    piece.face = f;
    piece.count = 0;
    for (int i = 0; i < poly.count; ++i) {
      const ClipPoint<T> p = evaluate(poly[i]);
      if (piece.count > 0 && same_point(piece.points[static_cast<size_t>(piece.count - 1)], p)) continue;
      piece.points[static_cast<size_t>(piece.count++)] = p;
    }
    while (piece.count > 1 && same_point(piece.points[0], piece.points[static_cast<size_t>(piece.count - 1)]))
      --piece.count;
    if (piece.count >= 3) ++out.piece_count;
  }

  // Only exact repeats are merged: two distinct points of a sliver may round to the same position,
  // and merging them would drop a piece that tiles part of the triangle in barycentric terms.
  static bool same_point(const ClipPoint<T>& a, const ClipPoint<T>& b) {
    return a.bary == b.bary && a.position == b.position && a.direction == b.direction;
  }

  const std::array<ClipCorner<T>, 3>& c_;
  T d_[kPlaneCount][3];
  std::array<uint16_t, 3> edge_in_plane_{};  // per edge: the planes that contain it entirely
  // Per edge and cube-corner line: the plane whose crossing stands for the line's clustered
  // crossings (find_corner_crossings), or -1.
  std::array<std::array<int8_t, 4>, 3> corner_crossing_{};
};

}  // namespace

template <class T>
void clip_triangle(const std::array<ClipCorner<T>, 3>& corners, ClipResult<T>& out) {
  TriangleClipper<T>(corners).run(out);
}

template void clip_triangle<float>(const std::array<ClipCorner<float>, 3>&, ClipResult<float>&);
template void clip_triangle<double>(const std::array<ClipCorner<double>, 3>&, ClipResult<double>&);

}  // namespace envmap
