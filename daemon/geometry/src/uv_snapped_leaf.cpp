// The last resort of the UV generator: a sub-triangle still too wide at the depth limit whose
// corners are not even pairwise within 90 degrees (wild normals, an eye on the surface). Clipping it
// face by face would be ill-conditioned — its flat triangle of directions may pass near the cube's
// centre — so it is drawn on one face, each point's direction projected onto that face and clamped:
// finite, inside the face, visibly approximate.
//
// What must stay exact is its border. The triangle across each edge clips that edge where it
// changes face (cube_clip.h: from the edge's own two ends, in a canonical order), and a snapped
// triangle that kept only its three corners would leave a T-junction at every such point. So the
// snapped triangle is clipped too, only to learn those points: the clip pieces' points on each edge
// are exactly the neighbour's, bit for bit, whatever the third corner. Its border is then the loop
// corner, edge points, corner, ..., in its own winding, fanned from its centroid (a fan from a
// corner would put zero-area triangles along the two edges at that corner, which hide the
// T-junctions they are meant to close). Interior clip points are not used: they are the
// ill-conditioned part, and nothing outside the triangle shares them.
//
// One kind of edge is not taken from the clip: one whose end directions are more than 90 degrees
// apart (an eye on a vertex, whose reflection turns over along its edges; opposite normals). Its
// chord of directions passes near the cube's centre, where all six boundary planes cross it within
// rounding of each other, in an order the third corner's rounding decides: the two triangles of
// such an edge find different points on it (run 838 of the stress suite: one crossing on one side,
// two a few ulps apart on the other). No regular leaf has such an edge (every leaf that is clipped
// has its corners pairwise within 90 degrees and within max_edge_angle_deg), so both of its
// triangles are snapped, and both apply this rule: the edge runs corner to corner, with no points.
// The decision is the dot product of the two ends' directions, which both triangles compute alike.
//
// The snapped face comes from the corner sum, or by the tie rule from the first corner when the sum
// vanishes; it never changes the border's positions, only where the triangle samples.
#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "geometry/vector_util.h"
#include "uv_emitter.h"

namespace envmap::uv_detail {
namespace {

// A clip piece has at most two points on one triangle edge, and an edge crosses at most five face
// boundaries: at most twelve before duplicates (each crossing is in both faces' pieces) are merged.
constexpr size_t kMaxEdgePoints = 2 * 6;

struct EdgePoints {
  std::array<const ClipPoint<float>*, kMaxEdgePoints> p{};
  size_t count = 0;
};

// The distinct clip points strictly inside edge (i, j), ordered from i to j by their weights.
EdgePoints points_on_edge(const ClipResult<float>& clip, int i, int j) {
  const int opposite = 3 - i - j;
  EdgePoints e;
  for (int k = 0; k < clip.piece_count; ++k) {
    const ClipPiece<float>& piece = clip.pieces[static_cast<size_t>(k)];
    for (int m = 0; m < piece.count; ++m) {
      const ClipPoint<float>& p = piece.points[static_cast<size_t>(m)];
      if (p.corner >= 0 || p.bary[opposite] != 0.0f) continue;
      bool seen = false;
      for (size_t q = 0; q < e.count && !seen; ++q) seen = e.p[q]->bary == p.bary && e.p[q]->position == p.position;
      if (!seen && e.count < kMaxEdgePoints) e.p[e.count++] = &p;
    }
  }
  std::sort(e.p.begin(), e.p.begin() + static_cast<std::ptrdiff_t>(e.count),
            [&](const ClipPoint<float>* a, const ClipPoint<float>* b) {
              if (a->bary[j] != b->bary[j]) return a->bary[j] < b->bary[j];
              return a->bary[i] > b->bary[i];
            });
  return e;
}

// Points whose direction is within this of face f's plane through the centre, or behind it, are
// pushed to it: the projection onto f stays finite.
constexpr float kMinMajor = 1e-3f;

}  // namespace

void TriangleEmitter::snapped_leaf(const Corner& a, const Corner& b, const Corner& c) {
  const std::array<const Corner*, 3> k = {&a, &b, &c};
  std::array<ClipCorner<float>, 3> in;
  for (size_t i = 0; i < 3; ++i) in[i] = {k[i]->position, k[i]->normal, k[i]->unit};
  clip_triangle(in, out_.clip);

  const glm::vec3 sum = a.unit + b.unit + c.unit;
  const CubeFace f = glm::dot(sum, sum) > 1e-12f ? select_face(sum) : a.face;
  const int axis = face_axis(f);
  const float sign = face_is_positive(f) ? 1.0f : -1.0f;
  // A direction inside f's cone maps as everywhere else (the same bits as the neighbour's vertex on
  // f); one outside is pushed in front of f's plane and its (s, t) clamped.
  auto snapped = [&](const glm::vec3& position, const glm::vec3& normal, glm::vec3 direction) {
    const float major = sign * direction[axis];
    if (!(major >= kMinMajor)) direction[axis] += sign * (kMinMajor - major);
    return add_vertex(uv_map_.vertex(f, position, normal, direction));
  };

  // The border loop, in the triangle's winding.
  std::array<uint32_t, 3 + 3 * kMaxEdgePoints> loop;
  size_t n = 0;
  for (int i = 0; i < 3; ++i) {
    const Corner& corner = *k[static_cast<size_t>(i)];
    loop[n++] = corner.face == f && corner.vertex != kNoVertex ? corner.vertex
                                                               : snapped(corner.position, corner.normal, corner.unit);
    const Corner& next = *k[static_cast<size_t>((i + 1) % 3)];
    if (!edge_clip_points_shared(corner, next)) continue;
    const EdgePoints edge = points_on_edge(out_.clip, i, (i + 1) % 3);
    for (size_t q = 0; q < edge.count; ++q) {
      const ClipPoint<float>& p = *edge.p[q];
      glm::vec3 normal;
      if (!safe_normalize(p.normal, normal)) {
        // As clip_vertex: the heavier end's normal, from the point's own data.
        const int j = (i + 1) % 3;
        normal = p.bary[i] >= p.bary[j] ? k[static_cast<size_t>(i)]->normal : k[static_cast<size_t>(j)]->normal;
      }
      loop[n++] = snapped(p.position, normal, p.direction);
    }
  }
  glm::vec3 centre_normal;
  if (!safe_normalize(a.normal + b.normal + c.normal, centre_normal)) centre_normal = a.normal;
  const uint32_t centre = snapped((a.position + b.position + c.position) / 3.0f, centre_normal, sum);
  for (size_t i = 0; i < n; ++i) add_triangle(f, centre, loop[i], loop[(i + 1) % n]);
}

}  // namespace envmap::uv_detail
