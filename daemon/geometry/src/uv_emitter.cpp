#include "uv_emitter.h"

#include <cmath>
#include <tuple>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "geometry/reflection.h"
#include "geometry/vector_util.h"
#include "uv_split_pattern.h"

namespace envmap::uv_detail {

AtlasUvMap::AtlasUvMap(const AtlasLayout& layout) {
  for (CubeFace f : kAllCubeFaces) {
    const glm::vec2 origin = layout.atlas_uv(f, glm::vec2(0.0f));
    face_uv_[static_cast<size_t>(face_index(f))] = {origin, layout.atlas_uv(f, glm::vec2(1.0f)) - origin};
  }
}

TriangleEmitter::TriangleEmitter(const UvOptions& options, glm::vec3 eye, const AtlasUvMap& uv_map, uint32_t base,
                                 ChunkOutput& out, PassLimits& limits)
    : opt_(options),
      box_(options.box_projection ? &*options.box_projection : nullptr),
      eye_(eye),
      uv_map_(uv_map),
      base_(base),
      out_(out),
      cos_max_(std::cos(glm::radians(options.max_edge_angle_deg))),
      limits_(limits),
      vertices_(limits.vertices),
      indices_(limits.indices),
      extra_cap_(limits.vertices.limit - base),
      index_cap_(limits.indices.limit) {}

void TriangleEmitter::over(ChunkOutput::Over what, size_t reached) {
  if (out_.over == ChunkOutput::Over::None) {
    out_.over = what;
    out_.over_reached = reached;
  }
  halted_ = true;
  limits_.stop.raise();
}

bool TriangleEmitter::make_corner(const glm::vec3& x, const glm::vec3& n, Corner& c) const {
  c.position = x;
  c.normal = n;
  if (!lookup_direction(x, n, eye_, box_, c.unit)) return false;
  c.face = select_face(c.unit);
  c.vertex = kNoVertex;
  return true;
}

void TriangleEmitter::triangle(const Corner& a, const Corner& b, const Corner& c) {
  if (edges_within_limit(a, b, c)) {
    leaf(a, b, c);
    return;
  }
  if (opt_.max_subdivision_depth == 0) {
    wide_leaf(a, b, c);
    return;
  }
  ++out_.stats.subdivided;
  out_.stack.clear();
  out_.stack.push_back(SubTriangle{{a, b, c}, 0});
  while (!out_.stack.empty()) {
    if (tick(kClipWork)) return;  // a triangle may split into 4^depth sub-triangles: poll among them
    const SubTriangle t = out_.stack.back();
    out_.stack.pop_back();
    subdivide_or_leaf(t);
  }
}

// The midpoint of an edge with the true reflection there. Symmetric in (a, b), so the triangle
// across the edge computes the same bits. False when the edge cannot be split (opposite normals,
// or the eye on the midpoint).
bool TriangleEmitter::midpoint(const Corner& a, const Corner& b, Corner& m) const {
  glm::vec3 n;
  if (!safe_normalize(a.normal + b.normal, n)) return false;
  return make_corner((a.position + b.position) * 0.5f, n, m);
}

void TriangleEmitter::subdivide_or_leaf(const SubTriangle& t) {
  const std::array<Corner, 3>& c = t.c;
  std::array<bool, 3> split{};
  std::array<Corner, 3> m;
  int splits = 0;
  if (t.depth < opt_.max_subdivision_depth)
    for (int e = 0; e < 3; ++e) {
      const Corner& p = c[static_cast<size_t>(e)];
      const Corner& q = c[static_cast<size_t>((e + 1) % 3)];
      split[static_cast<size_t>(e)] = wide(p, q) && midpoint(p, q, m[static_cast<size_t>(e)]);
      splits += split[static_cast<size_t>(e)] ? 1 : 0;
    }
  if (splits == 0) {
    if (edges_within_limit(c[0], c[1], c[2]))
      leaf(c[0], c[1], c[2]);
    else
      wide_leaf(c[0], c[1], c[2]);
    return;
  }
  const int d = t.depth + 1;
  split_triangle(c, m, split, [&](const Corner& x, const Corner& y, const Corner& z) {
    out_.stack.push_back(SubTriangle{{x, y, z}, d});
  });
}

uint32_t TriangleEmitter::add_vertex(const UvVertex& v) {
  if (!vertices_.take(1)) {
    over(ChunkOutput::Over::Vertices, vertices_.reached());
    return kNoVertex;  // never written: the buffer is discarded
  }
  if (out_.extra.size() == out_.extra.capacity()) reserve_within(out_.extra, out_.extra.size() + 1, extra_cap_);
  out_.extra.push_back(v);
  return base_ + static_cast<uint32_t>(out_.extra.size() - 1);
}

uint32_t TriangleEmitter::vertex_on(const Corner& c, CubeFace f) {
  if (c.vertex != kNoVertex && c.face == f) return c.vertex;
  return add_vertex(uv_map_.vertex(f, c.position, c.normal, c.unit));
}

void TriangleEmitter::leaf(const Corner& a, const Corner& b, const Corner& c) {
  if (opt_.fast_path && a.face == b.face && b.face == c.face) {
    ++out_.stats.single_face;
    add_triangle(a.face, vertex_on(a, a.face), vertex_on(b, a.face), vertex_on(c, a.face));
    return;
  }
  ++out_.stats.clipped;
  const std::array<const Corner*, 3> k = {&a, &b, &c};
  std::array<ClipCorner<float>, 3> in;
  for (size_t i = 0; i < 3; ++i) in[i] = {k[i]->position, k[i]->normal, k[i]->unit};
  clip_triangle(in, out_.clip);
  for (int p = 0; p < out_.clip.piece_count; ++p) {
    const ClipPiece<float>& piece = out_.clip.pieces[static_cast<size_t>(p)];
    std::array<uint32_t, kMaxPiecePoints> idx;
    for (int i = 0; i < piece.count; ++i) {
      const ClipPoint<float>& pt = piece.points[static_cast<size_t>(i)];
      idx[static_cast<size_t>(i)] =
          pt.corner >= 0 ? vertex_on(*k[static_cast<size_t>(pt.corner)], piece.face) : clip_vertex(piece.face, pt, k);
    }
    for (int i = 1; i + 1 < piece.count; ++i)
      add_triangle(piece.face, idx[0], idx[static_cast<size_t>(i)], idx[static_cast<size_t>(i) + 1]);
  }
}

// A clip point's normal is its interpolated one, normalised. Where that vanishes (opposite normals
// at an edge's ends) it falls back to the normal of the corner with the largest weight, ties broken
// by the normals' bits: a choice from the point's own data, so the triangle across an edge makes
// the same one.
uint32_t TriangleEmitter::clip_vertex(CubeFace f, const ClipPoint<float>& p, const std::array<const Corner*, 3>& k) {
  glm::vec3 n;
  if (!safe_normalize(p.normal, n)) {
    size_t best = 0;
    for (size_t i = 1; i < 3; ++i) {
      const glm::vec3 &ni = k[i]->normal, &nb = k[best]->normal;
      if (p.bary[i] > p.bary[best] ||
          (p.bary[i] == p.bary[best] && std::tie(ni.x, ni.y, ni.z) < std::tie(nb.x, nb.y, nb.z)))
        best = i;
    }
    n = k[best]->normal;
  }
  return add_vertex(uv_map_.vertex(f, p.position, n, p.direction));
}

// Still too wide at the depth limit. If the corners are pairwise within 90 degrees, clipping is
// still well conditioned and runs as usual; otherwise the triangle is snapped onto one face
// (uv_snapped_leaf.cpp).
void TriangleEmitter::wide_leaf(const Corner& a, const Corner& b, const Corner& c) {
  ++out_.stats.depth_limited;
  if (glm::dot(a.unit, b.unit) >= 0.0f && glm::dot(b.unit, c.unit) >= 0.0f && glm::dot(c.unit, a.unit) >= 0.0f) {
    leaf(a, b, c);
    return;
  }
  snapped_leaf(a, b, c);
}

}  // namespace envmap::uv_detail
