// Internal to the UV generator: its per-vertex pass for an unmoved mesh with unit normals (the
// daemon's common case), in SIMD. For every used vertex: the lookup direction (the reflection,
// normalised), its face by the tie rule, (s, t) and q on that face, and the output vertex.
//
// The SIMD path is Google Highway, dispatched at run time to the best target the CPU has (SSE4,
// AVX2, AVX-512 on x86; NEON, SVE on ARM). It performs the scalar path's IEEE operations in the
// scalar path's order (no fused multiply-add: the library builds with -ffp-contract=off, and no
// reciprocal estimates), so the two give the same bits; a vertex whose squared lengths leave the
// range where that holds (safe_normalize's slow path) or whose direction does not exist is handed to
// the scalar path. uv_simd_test checks every target this build and CPU offer against the scalar
// path, bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>

#include <glm/vec3.hpp>

#include "uv_emitter.h"

namespace envmap::uv_detail {

struct LookupPass {
  const glm::vec3* positions;     // world = object space (identity transform)
  const glm::vec3* unit_normals;  // MeshClusters::unit_normals
  const uint8_t* used;            // per mesh vertex: a kept triangle uses it
  glm::vec3 eye;
  const AtlasUvMap* uv_map;
  VertexLookup* lookup;  // per mesh vertex, written for used ones
  UvVertex* vertices;    // output vertices, written from `next` on in vertex order
};

// Vertices [begin, end): writes lookup[v] and vertices[next++] for each used v. Returns the first
// used vertex whose direction does not exist (the eye on it), kNoElement when there is none; the
// vertices before it are written.
size_t lookup_vertices(const LookupPass& pass, size_t begin, size_t end, uint32_t& next);
size_t lookup_vertices_scalar(const LookupPass& pass, size_t begin, size_t end, uint32_t& next);

// The Highway target lookup_vertices runs on ("AVX2", "SSE4", "EMU128", ...), for reports.
const char* lookup_simd_target();

}  // namespace envmap::uv_detail
