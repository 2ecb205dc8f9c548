// The UV buffer: a mesh clipped against the cube faces, every vertex carrying its face and its atlas
// coordinates, ready to draw with plain 2D texturing. It is what the daemon sends to thin clients.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/atlas_layout.h"

namespace envmap {

// One vertex, interleaved for a single GL vertex buffer (48 bytes, no padding).
struct UvVertex {
  glm::vec3 position;  // world space
  glm::vec3 normal;    // world space, unit length
  glm::vec2 uv;        // affine atlas coordinates (the paper): interpolate linearly
  glm::vec3 uvq;       // projective (u*q, v*q, q), q = |ma| of the interpolated reflection vector:
                       // divide per pixel (texture2DProj) for the exact central projection
  uint32_t face;       // CubeFace index 0..5
};
static_assert(sizeof(UvVertex) == 48, "UvVertex is a wire and GL layout");

struct FaceRange {
  uint32_t first_index = 0;  // into UvBuffer::indices
  uint32_t index_count = 0;  // a multiple of three
};

// What the generator did, for summaries and for the benchmark.
struct UvStats {
  uint64_t triangles_in = 0;   // triangles of the mesh
  uint64_t outside_view = 0;   // dropped by view-frustum culling before any other work
  uint64_t culled = 0;         // dropped by back-face culling (of those inside the view)
  uint64_t single_face = 0;    // took the fast path: all of it inside one face
  uint64_t clipped = 0;        // (sub)triangles that straddled faces and were clipped
  uint64_t subdivided = 0;     // triangles split because their reflections spread too wide
  uint64_t depth_limited = 0;  // sub-triangles still too wide at the depth limit (snapped to one face)
  uint64_t refined = 0;        // triangles of the refined mesh (UvOptions::max_direction_error), 0 if off
  // Of the kept mesh triangles, those refinement took whole because their cluster's bound showed
  // that no edge needed splitting (uv_refine_bound.h), without testing their edges.
  uint64_t refine_proven = 0;
  uint64_t triangles_out = 0;  // triangles in the buffer
  // With MeshClusters: the mesh's clusters, and those rejected whole (outside the view, or facing
  // away) without reading their triangles, which still count in outside_view or culled. 0 without.
  uint64_t clusters = 0;
  uint64_t clusters_skipped = 0;
  std::array<uint64_t, 6> triangles_per_face{};
};

struct UvBuffer {
  AtlasLayout layout;
  std::vector<UvVertex> vertices;
  std::vector<uint32_t> indices;     // triangles, grouped by face in face order
  std::array<FaceRange, 6> faces{};  // each face's slice of indices
  UvStats stats;

  void clear() {
    vertices.clear();
    indices.clear();
    faces = {};
    stats = {};
  }
};

}  // namespace envmap
