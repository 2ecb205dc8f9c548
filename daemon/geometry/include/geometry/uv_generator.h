// Generates the UV buffer for a mesh, an object transform and an eye position: reflection vectors
// per vertex, cube clipping for triangles that straddle faces, atlas UVs (affine and projective).
//
// The work a pose does not need is skipped: view-frustum and back-face culling (each optional)
// happen before any reflection or clipping; a vertex's reflection is computed once however many
// triangles share it, and only for vertices of kept triangles; triangles wholly inside one face take
// a fast path that only writes three indices; scratch memory lives in the generator and is reused,
// so the hot loop does not allocate per triangle.
//
// Large meshes are spread over the generator's worker threads: every pass is split into tasks of
// contiguous vertex or triangle ranges whose results are merged in range order, so the buffer is
// bit for bit the same whatever the thread count.
//
// A caller that serves meshes it does not trust (the daemon) bounds each call with UvLimits: the
// buffer's size, checked as it grows, and a cancel token, polled in every pass. What a call holds is
// then proportional to the mesh and to the limits, never to the buffer the mesh would have made.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>

#include <glm/vec3.hpp>

#include "common/cancel.h"
#include "common/result.h"
#include "geometry/mesh.h"
#include "geometry/mesh_clusters.h"
#include "geometry/reflection.h"
#include "geometry/transform.h"
#include "geometry/uv_buffer.h"
#include "geometry/view_pyramid.h"

namespace envmap {

struct UvOptions {
  AtlasLayout layout;
  bool cull_backfaces = false;
  // An edge whose end reflections are further apart than this is split at its midpoint, with the true
  // reflection there, before clipping. Capped at 90 degrees: below that the flat triangle of
  // reflections keeps at least 1/sqrt(3) from the cube centre, so interpolated directions stay sound.
  float max_edge_angle_deg = 90.0f;
  int max_subdivision_depth = 4;                // split levels per mesh triangle, 0 = never split
  std::optional<BoxProjection> box_projection;  // parallax correction for a box room
  // View-frustum culling: triangles wholly outside one side of this pyramid are dropped first. Its
  // apex is normally the eye; the buffer then only serves views inside the pyramid.
  std::optional<ViewPyramid> view_culling;
  // Error-bounded refinement, in texels of the face (layout.face_size); 0 = off. Before clipping,
  // mesh edges are split where the direction interpolated between their ends' lookup directions
  // misses the true one at their midpoint by more than this, recursively (edges down to 1/64 of
  // their mesh triangle), with the new vertices on the Phong surface through the mesh (Boubekeur and
  // Alexa 2008; phong_tessellation.h), whose positions and normals the buffer carries. Splits are
  // decided per edge, so the buffer stays watertight (uv_refine.h). The bound is on the midpoints
  // that decide the splits, not a guarantee everywhere: a triangle whose edges all pass is kept
  // whole. The refined mesh counts against UvLimits like the buffer. With MeshClusters, a cluster
  // that a conservative bound shows within it skips the edge tests, and a mesh whose kept clusters
  // all do skips refinement (uv_refine_bound.h): the same buffer, at about the unrefined cost.
  float max_direction_error = 0.0f;
  // The one-face fast path. Off sends every triangle through the clipper: the same buffer (only the
  // single_face and clipped counts differ), slower; it exists to measure what the fast path saves.
  bool fast_path = true;
  // Equal options give equal buffers for the same mesh, transform and eye (caches key on this).
  friend bool operator==(const UvOptions&, const UvOptions&) = default;
};

// Bounds on one generate() call. Not part of UvOptions: those say what buffer to make (and key the
// caches, compared with ==); these only say when to give up making it.
struct UvLimits {
  // UvBuffer::vertices (shared mesh vertices and those clipping and subdivision add) and
  // UvBuffer::indices. Checked before each element is added: a limit equal to the buffer's size
  // passes, one less fails with ErrorKind::LimitExceeded, naming the limit and the count reached,
  // whatever the thread count (a buffer that fits is the same bit for bit). Neither the
  // output nor the generator's scratch grows past what the limits allow (uv_budget.h: every vector is
  // capped at its limit; while several threads find a limit crossed, their lists together may hold
  // up to (threads - 1) * 4096 elements more).
  size_t max_vertices = SIZE_MAX;
  size_t max_indices = SIZE_MAX;
  // Polled by every task every 4096 vertices or triangles in every pass, and among the sub-triangles
  // of a subdivided one (a tenth to a few tenths of a millisecond of work); once it is set,
  // generate() returns ErrorKind::Cancelled. Must outlive the call.
  const CancelToken* cancel = nullptr;
};

// What a call will probably make and hold, before any work (estimate_uv_buffer).
struct UvEstimate {
  size_t vertices = 0;  // UvBuffer::vertices
  size_t indices = 0;   // UvBuffer::indices
  // The generator's scratch at these sizes, for a moved mesh (an identity transform needs 12 bytes
  // per vertex less); its vectors grow by doubling, so their capacities may reach twice the sizes.
  size_t scratch_bytes = 0;
  size_t output_bytes = 0;  // the buffer's vertices and indices
};

// A cheap estimate (constant time, whatever the mesh's size) of a generate() call's buffer and
// memory, for a caller that refuses or budgets work up front. It assumes a typical call: every
// triangle kept (no culling: back-face culling typically halves it), every mesh vertex used, and a
// closed smooth mesh whose normals cover the sphere about evenly, like the built-in shapes. Then
// nearly every triangle takes the fast path; those crossing a cube edge are clipped, and they add
// about 40 sqrt(triangles) vertices and 20 sqrt(triangles) triangles (measured on spheres, cubes and
// tori from 20 to 10^6 triangles; a torus, whose normals cover the sphere twice, adds about 60 and
// 30): the estimate takes 64 and 32. A mesh too coarse for max_edge_angle_deg is assumed split
// evenly to the depth its triangles' size calls for. On those meshes it is at most twice the actual
// buffer, never below (uv_generator_limits_test). It is not a bound: a mesh of jagged normals can
// need far more (up to 4^max_subdivision_depth times as many triangles); UvLimits is the hard bound.
UvEstimate estimate_uv_buffer(const Mesh& mesh, const UvOptions& options);

class UvGenerator {
 public:
  UvGenerator() : UvGenerator(1) {}
  // `threads` counts the caller: 1 (the default) runs on the caller alone, 0 uses one per hardware
  // thread. Meshes too small to split run on the caller whatever the count.
  explicit UvGenerator(unsigned threads);
  ~UvGenerator();
  UvGenerator(UvGenerator&&) noexcept;
  UvGenerator& operator=(UvGenerator&&) noexcept;

  unsigned threads() const;

  // Fills `out` (its storage is reused). Fails, naming the element, on a mesh that does not
  // validate, an eye that coincides with a vertex, a non-finite eye, or invalid options; with kind
  // LimitExceeded or Cancelled as `limits` say. `out` is then empty. The output never holds NaN or Inf.
  //
  // `clusters`, built from this mesh (MeshClusters::build; refused if its counts differ), lets the
  // culling skip whole clusters and an unmoved mesh use its unit normals: the same buffer and the
  // same stats, faster (mesh_clusters.h says where the two could part). An unmoved mesh with
  // clusters is not checked again for non-finite positions or bad normals: it passed
  // MeshClusters::build.
  Status generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye, const UvOptions& options,
                  UvBuffer& out, const UvLimits& limits = {}, const MeshClusters* clusters = nullptr);

  // The per-vertex pass runs in SIMD (on by default; scalar under box projection); off runs the
  // scalar path, which gives the same bits and the same errors (uv_simd_test), for tests and
  // benchmarks.
  void use_simd(bool on) { simd_ = on; }
  // The SIMD target the per-vertex pass dispatches to on this CPU ("AVX2", "NEON", ...).
  static const char* simd_target();

  // Bytes the generator holds between calls (its scratch vectors' capacities): proportional to the
  // largest mesh it saw and to the buffers it made, within the limits of the calls that made them.
  size_t scratch_bytes() const;

  struct Scratch;  // reused buffers; defined in the .cpp

 private:
  // Full: the whole call. AsRefined: the passes without refinement, making the buffer refinement
  // makes when it splits nothing (twice-normalised normals, the refined path's stats).
  enum class Route { Full, AsRefined };
  Status generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye, const UvOptions& options,
                  UvBuffer& out, const UvLimits& limits, const MeshClusters* clusters, Route route);
  bool clusters_within_bound(const MeshClusters& clusters, const ObjectTransform& transform, glm::vec3 eye,
                             const UvOptions& options);
  // Error-bounded refinement (options.max_direction_error): the call's status, or none where
  // refinement gave up and the passes are to run on the mesh as it is.
  std::optional<Status> generate_refined(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                                         const UvOptions& options, UvBuffer& out, const UvLimits& limits,
                                         const MeshClusters* clusters);

  std::unique_ptr<Scratch> scratch_;
  bool simd_ = true;
};

}  // namespace envmap
