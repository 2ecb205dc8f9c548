#include "geometry/uv_generator.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <glm/vector_relational.hpp>

#include "geometry/cube_clip.h"
#include "geometry/cube_face.h"
#include "geometry/vector_util.h"

namespace envmap {
namespace {

constexpr uint32_t kNoVertex = std::numeric_limits<uint32_t>::max();
constexpr int kMaxDepthCap = 8;

// A corner of a (sub)triangle as the generator sees it.
struct Corner {
  glm::vec3 position;   // world
  glm::vec3 normal;     // world, unit
  glm::vec3 unit;       // the lookup direction (reflection, or its box projection), unit length:
                        // the clipper is best conditioned on unit directions
  CubeFace face;        // face of `unit` by the tie rule
  uint32_t vertex;      // the shared output vertex on `face`, kNoVertex for subdivision points
};

struct SubTriangle {
  std::array<Corner, 3> c;
  int depth;
};

std::string vertex_error(size_t v, const char* what) { return "vertex " + std::to_string(v) + ": " + what; }

}  // namespace

struct UvGenerator::Scratch {
  std::vector<glm::vec3> world_position;  // per mesh vertex
  std::vector<uint32_t> remap;            // mesh vertex -> output vertex, kNoVertex if unused
  std::vector<uint32_t> kept;             // triangles that survived culling
  std::vector<Corner> corner;             // per mesh vertex, valid where remap != kNoVertex
  std::array<std::vector<uint32_t>, 6> face_indices;
  ClipResult<float> clip;
  std::vector<SubTriangle> stack;         // subdivision work list, capacity reused
};

UvGenerator::UvGenerator() : scratch_(std::make_unique<Scratch>()) {}
UvGenerator::~UvGenerator() = default;
UvGenerator::UvGenerator(UvGenerator&&) noexcept = default;
UvGenerator& UvGenerator::operator=(UvGenerator&&) noexcept = default;

namespace {

// Everything one generate() call needs; keeps the per-triangle functions free of long parameter lists.
class Run {
 public:
  Run(const UvOptions& options, glm::vec3 eye, UvBuffer& out, UvGenerator::Scratch& s)
      : opt_(options), eye_(eye), out_(out), s_(s),
        cos_max_(std::cos(glm::radians(options.max_edge_angle_deg))) {
    // atlas_uv as one multiply-add per face: the hot loop writes a UV for every vertex.
    for (CubeFace f : kAllCubeFaces) {
      const glm::vec2 origin = options.layout.atlas_uv(f, glm::vec2(0.0f));
      face_uv_[static_cast<size_t>(face_index(f))] = {origin, options.layout.atlas_uv(f, glm::vec2(1.0f)) - origin};
    }
  }

  bool make_corner(const glm::vec3& x, const glm::vec3& n, Corner& c) const {
    c.position = x;
    c.normal = n;
    if (!lookup_direction(x, n, eye_, opt_.box_projection ? &*opt_.box_projection : nullptr, c.unit)) return false;
    c.face = select_face(c.unit);
    c.vertex = kNoVertex;
    return true;
  }

  uint32_t add_vertex(CubeFace f, const glm::vec3& position, const glm::vec3& normal, const glm::vec3& direction) {
    return add_vertex_st(f, position, normal, face_st(f, direction), face_major(f, direction));
  }

  uint32_t add_vertex_st(CubeFace f, const glm::vec3& position, const glm::vec3& normal, glm::vec2 st, float q) {
    UvVertex& v = out_.vertices.emplace_back();
    v.position = position;
    v.normal = normal;
    const FaceUv& map = face_uv_[static_cast<size_t>(face_index(f))];
    v.uv = map.origin + st * map.extent;
    v.uvq = glm::vec3(v.uv * q, q);
    v.face = static_cast<uint32_t>(face_index(f));
    return static_cast<uint32_t>(out_.vertices.size() - 1);
  }

  void add_triangle(CubeFace f, uint32_t a, uint32_t b, uint32_t c) {
    std::vector<uint32_t>& list = s_.face_indices[static_cast<size_t>(face_index(f))];
    list.push_back(a);
    list.push_back(b);
    list.push_back(c);
  }

  void triangle(const Corner& a, const Corner& b, const Corner& c) {
    if (edges_within_limit(a, b, c)) {
      leaf(a, b, c);
      return;
    }
    if (opt_.max_subdivision_depth == 0) {
      wide_leaf(a, b, c);
      return;
    }
    ++out_.stats.subdivided;
    s_.stack.clear();
    s_.stack.push_back(SubTriangle{{a, b, c}, 0});
    while (!s_.stack.empty()) {
      const SubTriangle t = s_.stack.back();
      s_.stack.pop_back();
      subdivide_or_leaf(t);
    }
  }

 private:
  bool wide(const Corner& a, const Corner& b) const { return glm::dot(a.unit, b.unit) < cos_max_; }

  bool edges_within_limit(const Corner& a, const Corner& b, const Corner& c) const {
    return !wide(a, b) && !wide(b, c) && !wide(c, a);
  }

  // The midpoint of an edge with the true reflection there. Symmetric in (a, b), so the triangle
  // across the edge computes the same bits. False when the edge cannot be split (opposite normals,
  // or the eye on the midpoint).
  bool midpoint(const Corner& a, const Corner& b, Corner& m) const {
    glm::vec3 n;
    if (!safe_normalize(a.normal + b.normal, n)) return false;
    return make_corner((a.position + b.position) * 0.5f, n, m);
  }

  void subdivide_or_leaf(const SubTriangle& t) {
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
      if (edges_within_limit(c[0], c[1], c[2])) leaf(c[0], c[1], c[2]);
      else wide_leaf(c[0], c[1], c[2]);
      return;
    }
    const int d = t.depth + 1;
    auto push = [&](const Corner& x, const Corner& y, const Corner& z) { s_.stack.push_back(SubTriangle{{x, y, z}, d}); };
    if (splits == 3) {
      push(c[0], m[0], m[2]);
      push(m[0], c[1], m[1]);
      push(m[2], m[1], c[2]);
      push(m[0], m[1], m[2]);
      return;
    }
    // Rotate so the pattern is canonical: one split on edge 0, or two splits with edge 2 unsplit.
    int r = 0;
    if (splits == 1) while (!split[static_cast<size_t>(r)]) ++r;
    else while (split[static_cast<size_t>((r + 2) % 3)]) ++r;
    auto C = [&](int k) -> const Corner& { return c[static_cast<size_t>((k + r) % 3)]; };
    auto M = [&](int k) -> const Corner& { return m[static_cast<size_t>((k + r) % 3)]; };
    if (splits == 1) {
      push(C(0), M(0), C(2));
      push(M(0), C(1), C(2));
    } else {
      push(M(0), C(1), M(1));
      push(C(0), M(0), M(1));
      push(C(0), M(1), C(2));
    }
  }

  uint32_t vertex_on(const Corner& c, CubeFace f) {
    if (c.vertex != kNoVertex && c.face == f) return c.vertex;
    return add_vertex(f, c.position, c.normal, c.unit);
  }

  void leaf(const Corner& a, const Corner& b, const Corner& c) {
    if (a.face == b.face && b.face == c.face) {
      ++out_.stats.single_face;
      add_triangle(a.face, vertex_on(a, a.face), vertex_on(b, a.face), vertex_on(c, a.face));
      return;
    }
    ++out_.stats.clipped;
    const std::array<const Corner*, 3> k = {&a, &b, &c};
    std::array<ClipCorner<float>, 3> in;
    for (size_t i = 0; i < 3; ++i) in[i] = {k[i]->position, k[i]->normal, k[i]->unit};
    clip_triangle(in, s_.clip);
    const glm::vec3 fallback_normal = a.normal;
    for (int p = 0; p < s_.clip.piece_count; ++p) {
      const ClipPiece<float>& piece = s_.clip.pieces[static_cast<size_t>(p)];
      std::array<uint32_t, kMaxPiecePoints> idx;
      for (int i = 0; i < piece.count; ++i) {
        const ClipPoint<float>& pt = piece.points[static_cast<size_t>(i)];
        if (pt.corner >= 0) {
          idx[static_cast<size_t>(i)] = vertex_on(*k[static_cast<size_t>(pt.corner)], piece.face);
        } else {
          glm::vec3 n;
          if (!safe_normalize(pt.normal, n)) n = fallback_normal;
          idx[static_cast<size_t>(i)] = add_vertex(piece.face, pt.position, n, pt.direction);
        }
      }
      for (int i = 1; i + 1 < piece.count; ++i)
        add_triangle(piece.face, idx[0], idx[static_cast<size_t>(i)], idx[static_cast<size_t>(i + 1)]);
    }
  }

  // Still too wide at the depth limit. If the corners are pairwise within 90 degrees, clipping is
  // still well conditioned and runs as usual; otherwise the triangle is snapped to one face, each
  // corner projected onto it and clamped (finite, inside the face, visibly approximate).
  void wide_leaf(const Corner& a, const Corner& b, const Corner& c) {
    ++out_.stats.depth_limited;
    if (glm::dot(a.unit, b.unit) >= 0.0f && glm::dot(b.unit, c.unit) >= 0.0f && glm::dot(c.unit, a.unit) >= 0.0f) {
      leaf(a, b, c);
      return;
    }
    const glm::vec3 sum = a.unit + b.unit + c.unit;
    const CubeFace f = glm::dot(sum, sum) > 1e-12f ? select_face(sum) : a.face;
    const float sign = face_is_positive(f) ? 1.0f : -1.0f;
    std::array<uint32_t, 3> idx;
    const std::array<const Corner*, 3> k = {&a, &b, &c};
    for (size_t i = 0; i < 3; ++i) {
      const glm::vec3 scm = face_sc_tc_ma(f, k[i]->unit);
      const float ma = std::fmax(scm.z * sign, 1e-3f);
      const glm::vec2 st = glm::clamp((glm::vec2(scm.x, scm.y) / ma + 1.0f) * 0.5f, 0.0f, 1.0f);
      idx[i] = add_vertex_st(f, k[i]->position, k[i]->normal, st, ma);
    }
    add_triangle(f, idx[0], idx[1], idx[2]);
  }

  struct FaceUv {
    glm::vec2 origin, extent;  // atlas uv of (s, t) = (0, 0), and of (1, 1) minus it
  };
  std::array<FaceUv, 6> face_uv_;
  const UvOptions& opt_;
  glm::vec3 eye_;
  UvBuffer& out_;
  UvGenerator::Scratch& s_;
  float cos_max_;
};

Status validate_options(const UvOptions& o, glm::vec3 eye) {
  if (Status s = o.layout.validate(); !s) return s;
  if (!(o.max_edge_angle_deg > 0.0f && o.max_edge_angle_deg <= 90.0f))
    return Error{"max_edge_angle_deg must be in (0, 90], got " + std::to_string(o.max_edge_angle_deg)};
  if (o.max_subdivision_depth < 0 || o.max_subdivision_depth > kMaxDepthCap)
    return Error{"max_subdivision_depth must be in [0, " + std::to_string(kMaxDepthCap) + "], got " +
                 std::to_string(o.max_subdivision_depth)};
  if (!finite(eye)) return Error{"eye position is not finite"};
  if (o.box_projection) {
    const BoxProjection& b = *o.box_projection;
    if (!finite(b.min) || !finite(b.max) || !finite(b.centre)) return Error{"box projection: box is not finite"};
    if (!(b.min.x < b.max.x && b.min.y < b.max.y && b.min.z < b.max.z))
      return Error{"box projection: min must be below max on every axis"};
    if (glm::any(glm::lessThanEqual(b.centre, b.min)) || glm::any(glm::greaterThanEqual(b.centre, b.max)))
      return Error{"box projection: capture centre must be strictly inside the box"};
  }
  return ok_status();
}

}  // namespace

Status UvGenerator::generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                             const UvOptions& options, UvBuffer& out) {
  out.clear();
  out.layout = options.layout;
  if (Status s = validate_options(options, eye); !s) return s;
  const size_t nv = mesh.positions.size();
  if (mesh.normals.size() != nv)
    return Error{"mesh: " + std::to_string(nv) + " positions but " + std::to_string(mesh.normals.size()) + " normals"};
  if (mesh.indices.size() % 3 != 0)
    return Error{"mesh: index count " + std::to_string(mesh.indices.size()) + " is not a multiple of 3"};
  if (nv >= kNoVertex) return Error{"mesh: too many vertices (" + std::to_string(nv) + ")"};

  Scratch& s = *scratch_;
  const size_t nt = mesh.triangle_count();
  out.stats.triangles_in = nt;

  // Pass 1: world positions of every vertex (culling needs them before anything else). An identity
  // transform uses the mesh's own array; every position is checked either way.
  const glm::mat4& model = transform.model();
  const glm::vec3* world = mesh.positions.data();
  if (!transform.is_identity()) {
    s.world_position.resize(nv);
    for (size_t v = 0; v < nv; ++v) s.world_position[v] = glm::vec3(model * glm::vec4(mesh.positions[v], 1.0f));
    world = s.world_position.data();
  }
  for (size_t v = 0; v < nv; ++v) {
    if (!finite(world[v])) {
      out.clear();
      return Error{vertex_error(v, "position is not finite (after the object transform)")};
    }
  }

  // Pass 2: index checks, back-face culling, and which vertices the kept triangles use.
  s.remap.assign(nv, kNoVertex);
  s.kept.clear();
  s.kept.reserve(nt);
  const uint32_t* idx = mesh.indices.data();
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t i0 = idx[3 * t], i1 = idx[3 * t + 1], i2 = idx[3 * t + 2];
    if (i0 >= nv || i1 >= nv || i2 >= nv) {
      const uint32_t bad = i0 >= nv ? i0 : (i1 >= nv ? i1 : i2);
      out.clear();
      return Error{"triangle " + std::to_string(t) + ": index " + std::to_string(bad) + " out of range (mesh has " +
                   std::to_string(nv) + " vertices)"};
    }
    if (options.cull_backfaces) {
      const glm::vec3 p0 = world[i0];
      const glm::vec3 g = glm::cross(world[i1] - p0, world[i2] - p0);
      if (!(glm::dot(g, eye - p0) > 0.0f)) {
        ++out.stats.culled;
        continue;
      }
    }
    s.kept.push_back(static_cast<uint32_t>(t));
    s.remap[i0] = s.remap[i1] = s.remap[i2] = 0;  // marked; numbered in pass 3
  }

  // Pass 3: one reflection per used vertex, however many triangles share it.
  Run run(options, eye, out, s);
  s.corner.resize(nv);
  out.vertices.reserve(nv);
  const glm::mat3& nmat = transform.normal_matrix();
  for (size_t v = 0; v < nv; ++v) {
    if (s.remap[v] == kNoVertex) continue;
    const glm::vec3 n_obj = mesh.normals[v];
    if (!finite(n_obj)) {
      out.clear();
      return Error{vertex_error(v, "normal is not finite")};
    }
    glm::vec3 n;
    if (!safe_normalize(transform.is_identity() ? n_obj : nmat * n_obj, n)) {
      out.clear();
      return Error{vertex_error(v, "normal is zero")};
    }
    Corner& c = s.corner[v];
    if (!run.make_corner(world[v], n, c)) {
      out.clear();
      return Error{vertex_error(v, "the eye coincides with the vertex; its reflection is undefined")};
    }
    c.vertex = run.add_vertex(c.face, c.position, c.normal, c.unit);
    s.remap[v] = c.vertex;
  }

  // Pass 4: the fast path for one-face triangles, subdivision and clipping for the rest.
  for (std::vector<uint32_t>& list : s.face_indices) list.clear();
  for (uint32_t t : s.kept)
    run.triangle(s.corner[idx[3 * t]], s.corner[idx[3 * t + 1]], s.corner[idx[3 * t + 2]]);

  // Indices grouped by face, in face order.
  size_t total = 0;
  for (const std::vector<uint32_t>& list : s.face_indices) total += list.size();
  out.indices.resize(total);
  size_t at = 0;
  for (int f = 0; f < 6; ++f) {
    const std::vector<uint32_t>& list = s.face_indices[static_cast<size_t>(f)];
    if (!list.empty()) std::memcpy(out.indices.data() + at, list.data(), list.size() * sizeof(uint32_t));
    out.faces[static_cast<size_t>(f)] = FaceRange{static_cast<uint32_t>(at), static_cast<uint32_t>(list.size())};
    out.stats.triangles_per_face[static_cast<size_t>(f)] = list.size() / 3;
    at += list.size();
  }
  out.stats.triangles_out = total / 3;
  return ok_status();
}

}  // namespace envmap
