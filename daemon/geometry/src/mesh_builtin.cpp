#include "geometry/mesh_builtin.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace envmap {
namespace {

std::string format_float(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", static_cast<double>(v));
  return buf;
}

Error param_error(const char* shape, const std::string& what) { return Error{std::string(shape) + ": " + what}; }

Status check_at_least(const char* shape, const char* name, int value, int minimum) {
  if (value >= minimum) return ok_status();
  return param_error(shape, std::string(name) + " must be at least " + std::to_string(minimum) + " (got " +
                                std::to_string(value) + ")");
}

Status check_length(const char* shape, const char* name, float value) {
  if (std::isfinite(value) && value > 0.0f) return ok_status();
  return param_error(shape, std::string(name) + " must be positive and finite (got " + format_float(value) + ")");
}

Status check_triangle_budget(const char* shape, uint64_t triangles) {
  if (triangles <= kMaxBuiltinTriangles) return ok_status();
  return param_error(shape, std::to_string(triangles) + " triangles, more than the built-in limit of " +
                                std::to_string(kMaxBuiltinTriangles));
}

// Appends a vertex; position and unit normal are exact in double and rounded to float once here.
void add_vertex(Mesh& mesh, const glm::dvec3& position, const glm::dvec3& unit_normal) {
  mesh.positions.emplace_back(position);
  mesh.normals.emplace_back(unit_normal);
}

void add_triangle(Mesh& mesh, uint32_t a, uint32_t b, uint32_t c) {
  mesh.indices.insert(mesh.indices.end(), {a, b, c});
}

// Quad a-b-c-d, counter-clockwise seen from outside, as two triangles sharing the diagonal a-c.
void add_quad(Mesh& mesh, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  add_triangle(mesh, a, b, c);
  add_triangle(mesh, a, c, d);
}

// Vertex sharing by sorting instead of hashing: each slot (a place that needs a vertex) carries the
// key of the vertex it wants; slots with equal keys get the same id, ids numbered in key order.
// Deterministic, no per-element allocation, O(n log n).
struct KeyedSlot {
  uint64_t key;
  uint32_t slot;
};

// Fills id_of_slot (indexed by slot) and the distinct keys in id order; `slots` is reordered.
void share_by_key(std::vector<KeyedSlot>& slots, std::vector<uint32_t>& id_of_slot, std::vector<uint64_t>& keys) {
  std::sort(slots.begin(), slots.end(), [](const KeyedSlot& a, const KeyedSlot& b) { return a.key < b.key; });
  id_of_slot.assign(slots.size(), 0);
  keys.clear();
  for (const KeyedSlot& s : slots) {
    if (keys.empty() || keys.back() != s.key) keys.push_back(s.key);
    id_of_slot[s.slot] = static_cast<uint32_t>(keys.size() - 1);
  }
}

uint64_t edge_key(uint32_t a, uint32_t b) { return a < b ? (uint64_t{a} << 32) | b : (uint64_t{b} << 32) | a; }

// ---- icosahedron ---------------------------------------------------------------------------------

// The twelve vertices (+-1, +-phi, 0) and cyclic permutations, and twenty faces counter-clockwise
// seen from outside.
std::array<glm::dvec3, 12> icosahedron_vertices() {
  const double p = std::numbers::phi;
  return {{{-1, p, 0},
           {1, p, 0},
           {-1, -p, 0},
           {1, -p, 0},
           {0, -1, p},
           {0, 1, p},
           {0, -1, -p},
           {0, 1, -p},
           {p, 0, -1},
           {p, 0, 1},
           {-p, 0, -1},
           {-p, 0, 1}}};
}

constexpr std::array<uint32_t, 60> kIcosahedronFaces = {0, 11, 5, 0, 5,  1,  0,  1,  7,  0,  7, 10, 0, 10, 11,  //
                                                        1, 5,  9, 5, 11, 4,  11, 10, 2,  10, 7, 6,  7, 1,  8,   //
                                                        3, 9,  4, 3, 4,  2,  3,  2,  6,  3,  6, 8,  3, 8,  9,   //
                                                        4, 9,  5, 2, 4,  11, 6,  2,  10, 8,  6, 7,  9, 8,  1};

// One level of subdivision: every triangle into four, a new vertex at each edge's midpoint pushed
// onto the unit sphere. The two triangles of an edge find its midpoint through share_by_key.
void subdivide_on_sphere(std::vector<glm::dvec3>& directions, std::vector<uint32_t>& triangles) {
  const size_t corner_count = triangles.size();
  std::vector<KeyedSlot> slots(corner_count);
  // Slot 3t + e is the edge from corner e to corner e + 1 of triangle t.
  for (size_t t = 0; t < corner_count; t += 3)
    for (size_t e = 0; e < 3; ++e)
      slots[t + e] = {edge_key(triangles[t + e], triangles[t + (e + 1) % 3]), static_cast<uint32_t>(t + e)};
  std::vector<uint32_t> edge_of_slot;
  std::vector<uint64_t> edges;
  share_by_key(slots, edge_of_slot, edges);

  const auto first_midpoint = static_cast<uint32_t>(directions.size());
  directions.reserve(directions.size() + edges.size());
  for (uint64_t e : edges) {
    const glm::dvec3 sum = directions[e >> 32] + directions[e & 0xffffffffu];
    directions.push_back(glm::normalize(sum));
  }

  std::vector<uint32_t> finer;
  finer.reserve(corner_count * 4);
  for (size_t t = 0; t < corner_count; t += 3) {
    const uint32_t a = triangles[t], b = triangles[t + 1], c = triangles[t + 2];
    const uint32_t ab = first_midpoint + edge_of_slot[t];
    const uint32_t bc = first_midpoint + edge_of_slot[t + 1];
    const uint32_t ca = first_midpoint + edge_of_slot[t + 2];
    finer.insert(finer.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
  }
  triangles = std::move(finer);
}

// ---- smooth cube ---------------------------------------------------------------------------------

// A cube face: the lattice axis it is perpendicular to, on which side, and two in-face axes with
// u x v pointing outwards, so a quad walked +u then +v is counter-clockwise seen from outside.
struct CubeFaceAxes {
  int axis;
  bool positive;
  int u;
  int v;
};
constexpr std::array<CubeFaceAxes, 6> kCubeFaceAxes = {{
    {0, true, 1, 2},   // +X: y x z = +x
    {0, false, 2, 1},  // -X: z x y = -x
    {1, true, 2, 0},   // +Y: z x x = +y
    {1, false, 0, 2},  // -Y: x x z = -y
    {2, true, 0, 1},   // +Z: x x y = +z
    {2, false, 1, 0},  // -Z: y x x = -z
}};

}  // namespace

Result<Mesh> make_uv_sphere(const UvSphereParams& params) {
  constexpr const char* kShape = "uv sphere";
  if (Status s = check_at_least(kShape, "rings", params.rings, 2); !s) return s.error();
  if (Status s = check_at_least(kShape, "segments", params.segments, 3); !s) return s.error();
  if (Status s = check_length(kShape, "radius", params.radius); !s) return s.error();
  const auto rings = static_cast<uint32_t>(params.rings);
  const auto segments = static_cast<uint32_t>(params.segments);
  if (Status s = check_triangle_budget(kShape, 2 * uint64_t{segments} * (rings - 1)); !s) return s.error();

  Mesh mesh;
  const size_t vertex_count = size_t{segments} * (rings - 1) + 2;
  mesh.positions.reserve(vertex_count);
  mesh.normals.reserve(vertex_count);
  mesh.indices.reserve(size_t{6} * segments * (rings - 1));
  const double radius = params.radius;

  // Vertex 0 is the north pole (+y), then rings 1 .. rings-1 of `segments` vertices each, then the
  // south pole. Longitude runs from +x towards -z, so (down the meridian) x (along the ring) points out.
  const uint32_t north = 0;
  add_vertex(mesh, {0.0, radius, 0.0}, {0.0, 1.0, 0.0});
  for (uint32_t i = 1; i < rings; ++i) {
    const double theta = std::numbers::pi * i / rings;
    for (uint32_t j = 0; j < segments; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / segments;
      const glm::dvec3 n{std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi)};
      add_vertex(mesh, radius * n, n);
    }
  }
  const auto south = static_cast<uint32_t>(mesh.positions.size());
  add_vertex(mesh, {0.0, -radius, 0.0}, {0.0, -1.0, 0.0});

  const auto ring_vertex = [segments](uint32_t ring, uint32_t j) { return 1 + (ring - 1) * segments + j % segments; };
  for (uint32_t j = 0; j < segments; ++j) add_triangle(mesh, north, ring_vertex(1, j), ring_vertex(1, j + 1));
  for (uint32_t i = 1; i + 1 < rings; ++i)
    for (uint32_t j = 0; j < segments; ++j)
      add_quad(mesh, ring_vertex(i, j), ring_vertex(i + 1, j), ring_vertex(i + 1, j + 1), ring_vertex(i, j + 1));
  for (uint32_t j = 0; j < segments; ++j)
    add_triangle(mesh, south, ring_vertex(rings - 1, j + 1), ring_vertex(rings - 1, j));
  return mesh;
}

Result<Mesh> make_uv_sphere_with_triangles(size_t approx_triangles, float radius) {
  if (approx_triangles == 0) return param_error("uv sphere", "the requested triangle count must be positive");
  if (approx_triangles > kMaxBuiltinTriangles)
    return param_error("uv sphere", "requested " + std::to_string(approx_triangles) +
                                        " triangles, more than the built-in limit of " +
                                        std::to_string(kMaxBuiltinTriangles));
  // With segments = 2 * rings the count is 4 rings (rings - 1); solve for rings, then let segments
  // absorb the remainder: |2 segments (rings - 1) - approx| <= rings - 1 after rounding.
  const double approx = static_cast<double>(approx_triangles);
  const double rings_exact = (1.0 + std::sqrt(1.0 + approx)) / 2.0;
  const int rings = std::max(2, static_cast<int>(std::lround(rings_exact)));
  const int segments = std::max(3, static_cast<int>(std::lround(approx / (2.0 * (rings - 1)))));
  return make_uv_sphere({.rings = rings, .segments = segments, .radius = radius});
}

Result<Mesh> make_icosphere(const IcosphereParams& params) {
  constexpr const char* kShape = "icosphere";
  constexpr int kMaxLevel = 10;
  if (params.level < 0 || params.level > kMaxLevel)
    return param_error(
        kShape, "level must be in [0, " + std::to_string(kMaxLevel) + "] (got " + std::to_string(params.level) + ")");
  if (Status s = check_length(kShape, "radius", params.radius); !s) return s.error();

  std::vector<glm::dvec3> directions;
  directions.reserve(size_t{10} * (size_t{1} << (2 * params.level)) + 2);
  for (const glm::dvec3& v : icosahedron_vertices()) directions.push_back(glm::normalize(v));
  std::vector<uint32_t> triangles(kIcosahedronFaces.begin(), kIcosahedronFaces.end());
  for (int level = 0; level < params.level; ++level) subdivide_on_sphere(directions, triangles);

  Mesh mesh;
  mesh.positions.reserve(directions.size());
  mesh.normals.reserve(directions.size());
  const double radius = params.radius;
  for (const glm::dvec3& n : directions) add_vertex(mesh, radius * n, n);
  mesh.indices = std::move(triangles);
  return mesh;
}

Result<Mesh> make_torus(const TorusParams& params) {
  constexpr const char* kShape = "torus";
  if (Status s = check_length(kShape, "major_radius", params.major_radius); !s) return s.error();
  if (Status s = check_length(kShape, "minor_radius", params.minor_radius); !s) return s.error();
  // minor >= major would make the tube pass through the axis: a horn or spindle torus, which
  // intersects itself.
  if (!(params.minor_radius < params.major_radius))
    return param_error(kShape, "minor_radius (" + format_float(params.minor_radius) +
                                   ") must be less than major_radius (" + format_float(params.major_radius) + ")");
  if (!std::isfinite(params.major_radius + params.minor_radius))
    return param_error(kShape, "major_radius + minor_radius overflows float");
  if (Status s = check_at_least(kShape, "major_segments", params.major_segments, 3); !s) return s.error();
  if (Status s = check_at_least(kShape, "minor_segments", params.minor_segments, 3); !s) return s.error();
  const auto around = static_cast<uint32_t>(params.major_segments);
  const auto tube = static_cast<uint32_t>(params.minor_segments);
  if (Status s = check_triangle_budget(kShape, 2 * uint64_t{around} * tube); !s) return s.error();

  Mesh mesh;
  const size_t vertex_count = size_t{around} * tube;
  mesh.positions.reserve(vertex_count);
  mesh.normals.reserve(vertex_count);
  mesh.indices.reserve(6 * vertex_count);
  const double major = params.major_radius, minor = params.minor_radius;
  // u runs around the ring from +x towards -z, v around the tube from the outer equator towards +y:
  // (along u) x (along v) points out of the tube.
  for (uint32_t i = 0; i < around; ++i) {
    const double u = 2.0 * std::numbers::pi * i / around;
    const glm::dvec3 centre{major * std::cos(u), 0.0, -major * std::sin(u)};
    for (uint32_t j = 0; j < tube; ++j) {
      const double v = 2.0 * std::numbers::pi * j / tube;
      const glm::dvec3 n{std::cos(v) * std::cos(u), std::sin(v), -std::cos(v) * std::sin(u)};
      add_vertex(mesh, centre + minor * n, n);
    }
  }
  const auto vertex = [around, tube](uint32_t i, uint32_t j) { return (i % around) * tube + j % tube; };
  for (uint32_t i = 0; i < around; ++i)
    for (uint32_t j = 0; j < tube; ++j)
      add_quad(mesh, vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1));
  return mesh;
}

Result<Mesh> make_smooth_cube(const SmoothCubeParams& params) {
  constexpr const char* kShape = "smooth cube";
  if (Status s = check_at_least(kShape, "subdivisions", params.subdivisions, 1); !s) return s.error();
  if (Status s = check_length(kShape, "half_size", params.half_size); !s) return s.error();
  const auto n = static_cast<uint32_t>(params.subdivisions);
  if (Status s = check_triangle_budget(kShape, 12 * uint64_t{n} * n); !s) return s.error();

  // Each face is an (n+1) x (n+1) grid of points of the integer lattice [0, n]^3; points on cube
  // edges and corners belong to two or three faces and are shared through their lattice key.
  const uint64_t side = uint64_t{n} + 1;
  const size_t points_per_face = static_cast<size_t>(side * side);
  std::vector<KeyedSlot> slots;
  slots.reserve(6 * points_per_face);
  for (size_t f = 0; f < kCubeFaceAxes.size(); ++f) {
    const CubeFaceAxes& face = kCubeFaceAxes[f];
    for (uint32_t q = 0; q <= n; ++q)
      for (uint32_t p = 0; p <= n; ++p) {
        std::array<uint64_t, 3> lattice{};
        lattice[static_cast<size_t>(face.axis)] = face.positive ? n : 0;
        lattice[static_cast<size_t>(face.u)] = p;
        lattice[static_cast<size_t>(face.v)] = q;
        const uint64_t key = lattice[0] + side * (lattice[1] + side * lattice[2]);
        slots.push_back({key, static_cast<uint32_t>(slots.size())});
      }
  }
  std::vector<uint32_t> vertex_of_slot;
  std::vector<uint64_t> keys;
  share_by_key(slots, vertex_of_slot, keys);

  Mesh mesh;
  mesh.positions.reserve(keys.size());
  mesh.normals.reserve(keys.size());
  const double half = params.half_size;
  for (uint64_t key : keys) {
    const glm::dvec3 lattice{static_cast<double>(key % side), static_cast<double>(key / side % side),
                             static_cast<double>(key / (side * side))};
    const glm::dvec3 position = half * (2.0 * lattice / static_cast<double>(n) - 1.0);
    add_vertex(mesh, position, glm::normalize(position));
  }

  mesh.indices.reserve(36 * size_t{n} * n);
  for (size_t f = 0; f < kCubeFaceAxes.size(); ++f) {
    const auto grid = [&](uint32_t p, uint32_t q) {
      return vertex_of_slot[f * points_per_face + size_t{q} * side + p];
    };
    for (uint32_t q = 0; q < n; ++q)
      for (uint32_t p = 0; p < n; ++p) add_quad(mesh, grid(p, q), grid(p + 1, q), grid(p + 1, q + 1), grid(p, q + 1));
  }
  return mesh;
}

}  // namespace envmap
