// Internal to the UV generator: its per-vertex pass. For every used mesh vertex: the world normal,
// the lookup direction (the reflection, box-projected when asked, normalised), its face by the tie
// rule, (s, t) and q on that face, and the output vertex; and the checks of the input that the pass
// makes on the way (finite positions and normals, non-zero normals, the eye off the vertex).
//
// Two paths give the same bits. The scalar path is the reference. The SIMD path is Google Highway,
// dispatched at run time to the best target the CPU has (SSE4, AVX2, AVX-512 on x86; NEON, SVE on
// ARM); it performs the scalar path's IEEE operations in the scalar path's order (no fused
// multiply-add: the library builds with -ffp-contract=off; no reciprocal estimates), and hands the
// scalar path every vertex it cannot do the same way: a squared length outside safe_normalize's fast
// range, a non-finite input, and whole blocks where a check fails (so the first failure in vertex
// order is the one reported), and everything under box projection. uv_simd_test checks every target
// this build and CPU offer against the scalar path, bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "geometry/reflection.h"
#include "uv_emitter.h"

namespace envmap::uv_detail {

struct LookupPass {
  const glm::vec3* positions;      // world space (after the object transform)
  const glm::vec3* normals;        // object space, as the mesh has them; or unit (below)
  const glm::mat3* normal_matrix;  // null for an unmoved mesh
  // An unmoved mesh that passed MeshClusters::build: `normals` are its unit_normals (no transform,
  // no normalising), and neither they nor the positions are checked again. Otherwise every
  // vertex's position (used or not) is checked finite and each used normal checked and normalised.
  bool prevalidated;
  const uint8_t* used;  // per mesh vertex: a kept triangle uses it
  glm::vec3 eye;
  const BoxProjection* box;  // null: no box projection
  const AtlasUvMap* uv_map;
  VertexLookup* lookup;  // per mesh vertex, written for used ones
  UvVertex* vertices;    // output vertices, written from `next` on in vertex order
  // Each normal normalised once more after the above, as a refined mesh's normals are (refinement
  // normalises them, the pass again), so that the buffer matches the refined path's bit for bit.
  bool renormalize = false;
};

// The first vertex that failed a check, and why; vertex kNoElement when none did.
struct LookupFailure {
  size_t vertex = kNoElement;
  const char* what = nullptr;
};

// The records of used vertex v on face f: its lookup and its output vertex, numbered next++. Both
// paths write through here.
inline void record_vertex(const LookupPass& pass, size_t v, const glm::vec3& unit, CubeFace f, const glm::vec3& normal,
                          glm::vec2 st, float q, uint32_t& next) {
  VertexLookup& l = pass.lookup[v];
  l.unit = unit;
  l.output = next;
  l.face = f;
  pass.uv_map->write(pass.vertices[next++], f, pass.positions[v], normal, st, q);
}

// Vertices [begin, end): writes lookup[v] and vertices[next++] for each used v, in order, stopping at
// the first failure (the vertices before it are written).
LookupFailure lookup_vertices(const LookupPass& pass, size_t begin, size_t end, uint32_t& next);
LookupFailure lookup_vertices_scalar(const LookupPass& pass, size_t begin, size_t end, uint32_t& next);

// The Highway target lookup_vertices runs on ("AVX2", "SSE4", "EMU128", ...), for reports.
const char* lookup_simd_target();

}  // namespace envmap::uv_detail
