#include "geometry/uv_generator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include "common/worker_pool.h"
#include "geometry/vector_util.h"
#include "uv_budget.h"
#include "uv_emitter.h"
#include "uv_lookup_kernel.h"
#include "uv_refine.h"
#include "uv_refine_bound.h"

namespace envmap {
namespace {

using uv_detail::AtlasUvMap;
using uv_detail::ChunkOutput;
using uv_detail::Corner;
using uv_detail::kClipWork;
using uv_detail::kNoElement;
using uv_detail::kNoVertex;
using uv_detail::kPollBlock;
using uv_detail::PassLimits;
using uv_detail::reserve_within;
using uv_detail::SharedCount;
using uv_detail::StopFlag;
using uv_detail::TriangleEmitter;
using uv_detail::VertexLookup;

constexpr int kMaxDepthCap = 8;
// Below this many triangles per task the wake-ups cost more than the split saves.
constexpr size_t kTrianglesPerTask = 16384;
// Elements the merge copies between polls (1.5 MB of vertices).
constexpr size_t kCopyBlock = size_t{1} << 15;

std::string vertex_error(size_t v, const char* what) { return "vertex " + std::to_string(v) + ": " + what; }

// "UV buffer: more than max_vertices = 1000 vertices (reached 1001 at triangle 12)"
Error limit_error(const char* limit_name, size_t limit, const char* what, size_t reached, const std::string& where) {
  return Error{"UV buffer: more than " + std::string(limit_name) + " = " + std::to_string(limit) + " " + what +
                   " (reached " + std::to_string(reached) + " at " + where + ")",
               ErrorKind::LimitExceeded};
}

// [begin, end) of task k of `tasks` over n elements.
struct Range {
  size_t begin, end;
};
Range task_range(size_t k, size_t tasks, size_t n) { return {n * k / tasks, n * (k + 1) / tasks}; }

// The first failure a vertex task found; tasks cover ascending ranges, so the lowest task's is the
// mesh's first.
struct VertexTask {
  size_t used = 0;            // vertices of kept triangles in the range
  uint32_t first_output = 0;  // output index of the range's first used vertex
  size_t bad_vertex = kNoElement;
  const char* what = nullptr;
  void fail(size_t v, const char* why) {
    if (bad_vertex == kNoElement) {
      bad_vertex = v;
      what = why;
    }
  }
};

Status validate_options(const UvOptions& o, glm::vec3 eye) {
  if (Status s = o.layout.validate(); !s) return s;
  if (!(o.max_edge_angle_deg > 0.0f && o.max_edge_angle_deg <= 90.0f))
    return Error{"max_edge_angle_deg must be in (0, 90], got " + std::to_string(o.max_edge_angle_deg)};
  if (!(o.max_direction_error >= 0.0f && std::isfinite(o.max_direction_error)))
    return Error{"max_direction_error must be finite and at least 0 (0 = off), got " +
                 std::to_string(o.max_direction_error)};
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
  if (o.view_culling)
    if (Status s = validate_view_pyramid(*o.view_culling); !s) return s;
  return ok_status();
}

}  // namespace

struct UvGenerator::Scratch {
  explicit Scratch(unsigned threads) : pool(threads) {}
  WorkerPool pool;
  std::vector<glm::vec3> world_position;  // per mesh vertex (non-identity transforms)
  std::vector<uint8_t> outside;           // per mesh vertex: view_pyramid outside_planes
  std::vector<uint8_t> used;              // per mesh vertex: a kept triangle uses it
  std::vector<VertexLookup> lookup;       // per used mesh vertex
  std::vector<VertexTask> vertex_tasks;
  std::vector<ChunkOutput> chunks;  // per triangle task
  uv_detail::RefineScratch refine;  // the refined mesh (max_direction_error)
};

namespace {

// What the per-triangle culling reads and writes, as plain pointers and values.
struct CullInputs {
  const uint32_t* indices;
  const glm::vec3* positions;
  const uint8_t* outside;  // null without view culling
  uint8_t* used;
  uint32_t* kept;
  glm::vec3 eye;
  uint32_t vertex_count;
};
struct CullCounts {
  size_t kept = 0;
  uint64_t outside_view = 0, culled = 0;
};

// The per-triangle tests over [b, end); false at a bad index (stored in first_bad). `cull` off skips
// the back-face test (a cluster found facing the eye). Every input is copied into a local first, and
// the counts too: through a reference or a capture they would be reloaded and stored around every
// byte store into `used`, which may alias anything (measured: twice as slow).
bool cull_range(const CullInputs& in, size_t b, size_t end, bool cull, CullCounts& counts, size_t& first_bad) {
  const uint32_t* const ixl = in.indices;
  const glm::vec3* const posl = in.positions;
  const uint8_t* const outl = in.outside;
  uint8_t* const usedl = in.used;
  uint32_t* const keptl = in.kept;
  const glm::vec3 el = in.eye;
  const uint32_t nl = in.vertex_count;
  size_t kept_n = counts.kept;
  uint64_t outside_n = counts.outside_view, culled_n = counts.culled;
  bool ok = true;
  for (size_t t = b; t < end; ++t) {
    const uint32_t i0 = ixl[3 * t], i1 = ixl[3 * t + 1], i2 = ixl[3 * t + 2];
    if (i0 >= nl || i1 >= nl || i2 >= nl) {
      first_bad = t;
      ok = false;
      break;
    }
    if (outl && (outl[i0] & outl[i1] & outl[i2]) != 0) {
      ++outside_n;
      continue;
    }
    if (cull) {
      const glm::vec3 p0 = posl[i0];
      const glm::vec3 g = glm::cross(posl[i1] - p0, posl[i2] - p0);
      if (!(glm::dot(g, el - p0) > 0.0f)) {
        ++culled_n;
        continue;
      }
    }
    keptl[kept_n++] = static_cast<uint32_t>(t);
    // Tasks share vertices at their borders; they all store the same value.
    for (uint32_t i : {i0, i1, i2}) std::atomic_ref<uint8_t>(usedl[i]).store(1, std::memory_order_relaxed);
  }
  counts.kept = kept_n;
  counts.outside_view = outside_n;
  counts.culled = culled_n;
  return ok;
}

// A cluster dropped whole for facing away, counted as the per-triangle tests would: those wholly
// outside one view plane first.
void count_faces_away(const CullInputs& in, const MeshCluster& cl, CullCounts& counts) {
  if (!in.outside) {
    counts.culled += cl.triangle_count;
    return;
  }
  const uint32_t n = in.vertex_count;
  for (size_t t = cl.first_triangle, end = t + cl.triangle_count; t < end; ++t) {
    const uint32_t i0 = in.indices[3 * t], i1 = in.indices[3 * t + 1], i2 = in.indices[3 * t + 2];
    const bool out_of_view = i0 < n && i1 < n && i2 < n && (in.outside[i0] & in.outside[i1] & in.outside[i2]) != 0;
    ++(out_of_view ? counts.outside_view : counts.culled);
  }
}

// One generate() call on the mesh as given (no refinement): its inputs, its limits, and the state
// its passes hand on, with one method per pass over the generator's scratch. `as_refined`: the
// buffer refinement makes when it takes every triangle whole (UvGenerator::Route::AsRefined).
class GenerateCall {
 public:
  GenerateCall(UvGenerator::Scratch& s, const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
               const UvOptions& options, UvBuffer& out, const UvLimits& limits, const MeshClusters* clusters, bool simd,
               bool as_refined)
      : s_(s),
        mesh_(mesh),
        transform_(transform),
        eye_(eye),
        options_(options),
        out_(out),
        limits_(limits),
        clusters_(clusters),
        simd_(simd),
        as_refined_(as_refined),
        stop_(limits.cancel),
        // Output vertices are addressed by 32-bit indices: that caps the count whatever the caller allows.
        vertex_limit_(std::min(limits.max_vertices, size_t{kNoVertex} - 1)),
        // FaceRange holds 32-bit index offsets: the same for indices.
        index_limit_(std::min<size_t>(limits.max_indices, UINT32_MAX)) {}

  Status fail(Error e) {
    out_.clear();
    return e;
  }

  // The options, the eye and the mesh's shape (the passes check its contents).
  Status validate() {
    // The vectors keep their size between calls and every element is overwritten: resizing to about
    // the same size again costs nothing, where clear() then resize() would zero megabytes per frame.
    out_.layout = options_.layout;
    out_.faces = {};
    out_.stats = {};
    if (stop_.poll()) return cancelled();
    if (Status st = validate_options(options_, eye_); !st) return fail(st.error());
    const size_t nv = mesh_.positions.size();
    if (mesh_.normals.size() != nv)
      return fail(
          Error{"mesh: " + std::to_string(nv) + " positions but " + std::to_string(mesh_.normals.size()) + " normals"});
    if (mesh_.indices.size() % 3 != 0)
      return fail(Error{"mesh: index count " + std::to_string(mesh_.indices.size()) + " is not a multiple of 3"});
    if (nv >= kNoVertex) return fail(Error{"mesh: too many vertices (" + std::to_string(nv) + ")"});
    if (clusters_ && !clusters_->matches(mesh_))
      return fail(Error{"mesh clusters were built for another mesh (" + std::to_string(nv) + " vertices, " +
                        std::to_string(mesh_.triangle_count()) + " triangles here)"});
    return ok_status();
  }

  // Passes 1 to 4 and the merge.
  Status run() {
    plan_tasks();
    if (Status st = transform_vertices(); !st) return st;
    if (Status st = cull_triangles(); !st) return st;
    if (Status st = count_used_vertices(); !st) return st;
    if (Status st = look_up_vertices(); !st) return st;
    if (Status st = emit_triangles(); !st) return st;
    if (Status st = merge(); !st) return st;
    sum_stats();
    return ok_status();
  }

 private:
  Status cancelled() { return fail(Error{"UV generation cancelled", ErrorKind::Cancelled}); }
  Status over_vertices(size_t reached, const std::string& where) {
    return fail(limit_error(limits_.max_vertices < kNoVertex ? "max_vertices" : "32-bit vertex indices", vertex_limit_,
                            "vertices", reached, where));
  }
  Status over_indices(size_t reached, const std::string& where) {
    return fail(limit_error(limits_.max_indices <= UINT32_MAX ? "max_indices" : "32-bit index ranges", index_limit_,
                            "indices", reached, where));
  }

  // Triangle task k's range. With clusters, triangle tasks are runs of whole clusters (one task's
  // triangles, as without, a contiguous range in mesh order, so the merge gives the same buffer).
  Range triangle_task(size_t k) const {
    if (!clusters_) return task_range(k, tasks_, nt_);
    const Range c = task_range(k, tasks_, cluster_count_);
    return {c.begin < cluster_count_ ? cluster_list_[c.begin].first_triangle : nt_,
            c.end < cluster_count_ ? cluster_list_[c.end].first_triangle : nt_};
  }

  void plan_tasks() {
    nv_ = mesh_.positions.size();
    nt_ = mesh_.triangle_count();
    out_.stats.triangles_in = nt_;
    tasks_ = s_.pool.threads() == 1 ? 1 : std::clamp<size_t>(nt_ / kTrianglesPerTask, 1, 4 * s_.pool.threads());
    cluster_list_ = clusters_ ? clusters_->clusters().data() : nullptr;
    cluster_count_ = clusters_ ? clusters_->clusters().size() : 0;
    s_.vertex_tasks.assign(tasks_, VertexTask{});
    s_.chunks.resize(tasks_);
    for (ChunkOutput& c : s_.chunks) c.reset();
  }

  // Pass 1, per vertex: world positions (culling needs them before anything else; an identity
  // transform uses the mesh's own array) and which view planes they are outside of. Nothing to do
  // for an identity transform without view culling. Positions are checked in pass 3, which reads
  // every vertex anyway: culling a triangle with a non-finite corner is harmless, as the error
  // then discards the buffer.
  Status transform_vertices() {
    const glm::mat4& model = transform_.model();
    moved_ = !transform_.is_identity();
    if (moved_) s_.world_position.resize(nv_);
    world_ = moved_ ? s_.world_position.data() : mesh_.positions.data();
    view_ = options_.view_culling ? &*options_.view_culling : nullptr;
    if (view_) s_.outside.resize(nv_);
    s_.used.assign(nv_, 0);
    if (moved_ || view_)
      s_.pool.run(tasks_, [&](size_t k) {
        const Range r = task_range(k, tasks_, nv_);
        for (size_t b = r.begin; b < r.end; b += kPollBlock) {
          if (stop_.poll()) return;
          for (size_t v = b, e = std::min(r.end, b + kPollBlock); v < e; ++v) {
            if (moved_) s_.world_position[v] = glm::vec3(model * glm::vec4(mesh_.positions[v], 1.0f));
            if (view_) s_.outside[v] = outside_planes(*view_, world_[v]);
          }
        }
      });
    if (stop_.raised()) return cancelled();
    return ok_status();
  }

  // Pass 2, per triangle: index checks, culling, and which vertices the kept triangles use. With
  // clusters, a cluster outside the view or facing away is dropped whole first.
  Status cull_triangles() {
    if (clusters_) culler_.emplace(transform_, eye_, view_, options_.cull_backfaces);
    s_.pool.run(tasks_, [&](size_t k) { cull_task(k); });
    if (stop_.raised()) return cancelled();
    const uint32_t* idx = mesh_.indices.data();
    for (const ChunkOutput& c : s_.chunks)
      if (c.first_bad_triangle != kNoElement) {
        const size_t t = c.first_bad_triangle;
        const uint32_t i0 = idx[3 * t], i1 = idx[3 * t + 1], i2 = idx[3 * t + 2];
        const uint32_t bad = i0 >= nv_ ? i0 : (i1 >= nv_ ? i1 : i2);
        return fail(Error{"triangle " + std::to_string(t) + ": index " + std::to_string(bad) +
                          " out of range (mesh has " + std::to_string(nv_) + " vertices)"});
      }
    return ok_status();
  }

  void cull_task(size_t k) {
    const Range r = triangle_task(k);
    ChunkOutput& c = s_.chunks[k];
    if (c.kept.size() < r.end - r.begin) c.kept.resize(r.end - r.begin);
    const CullInputs in{mesh_.indices.data(), world_, view_ ? s_.outside.data() : nullptr, s_.used.data(),
                        c.kept.data(),        eye_,   static_cast<uint32_t>(nv_)};
    CullCounts counts;
    uint64_t clusters_skipped = 0;
    if (culler_) {
      const Range cr = task_range(k, tasks_, cluster_count_);
      size_t since_poll = 0;
      for (size_t j = cr.begin; j < cr.end; ++j) {
        if ((since_poll += kMaxClusterTriangles) >= kPollBlock) {
          since_poll = 0;
          if (stop_.poll()) return;
        }
        const MeshCluster& cl = cluster_list_[j];
        const size_t first = cl.first_triangle, end = first + cl.triangle_count;
        switch (culler_->test(cl)) {
          case ClusterCuller::Verdict::Visit:
            if (!cull_range(in, first, end, options_.cull_backfaces, counts, c.first_bad_triangle)) return;
            continue;
          case ClusterCuller::Verdict::FacesEye:
            if (!cull_range(in, first, end, false, counts, c.first_bad_triangle)) return;
            continue;
          case ClusterCuller::Verdict::OutsideView: counts.outside_view += cl.triangle_count; break;
          case ClusterCuller::Verdict::FacesAway: count_faces_away(in, cl, counts); break;
        }
        ++clusters_skipped;
      }
    } else {
      for (size_t b = r.begin; b < r.end; b += kPollBlock) {
        if (stop_.poll()) return;
        if (!cull_range(in, b, std::min(r.end, b + kPollBlock), options_.cull_backfaces, counts, c.first_bad_triangle))
          break;
      }
    }
    c.kept_count = counts.kept;
    c.stats.outside_view = counts.outside_view;
    c.stats.culled = counts.culled;
    c.clusters_skipped = clusters_skipped;
  }

  // Pass 3a: each task counts its used vertices, so that it knows where its own output vertices
  // start (output vertices keep the mesh's order).
  Status count_used_vertices() {
    s_.pool.run(tasks_, [&](size_t k) {
      const Range r = task_range(k, tasks_, nv_);
      size_t n = 0;
      for (size_t b = r.begin; b < r.end; b += kPollBlock) {
        if (stop_.poll()) return;
        for (size_t v = b, e = std::min(r.end, b + kPollBlock); v < e; ++v) n += s_.used[v];
      }
      s_.vertex_tasks[k].used = n;
    });
    if (stop_.raised()) return cancelled();
    base_count_ = 0;
    for (VertexTask& task : s_.vertex_tasks) {
      task.first_output = static_cast<uint32_t>(base_count_);
      base_count_ += task.used;
    }
    // The shared vertices alone may be too many: refused before the buffer is sized for them, naming
    // the used vertex that crosses the limit.
    if (base_count_ > vertex_limit_) {
      size_t v = 0;
      for (size_t count = 0; count <= vertex_limit_; ++v) count += s_.used[v];
      return over_vertices(vertex_limit_ + 1, "mesh vertex " + std::to_string(v - 1) + "; the kept triangles use " +
                                                  std::to_string(base_count_) + " mesh vertices");
    }
    return ok_status();
  }

  // Pass 3b, per used vertex: one reflection however many triangles share it (and, for every
  // vertex, the position check).
  Status look_up_vertices() {
    s_.lookup.resize(nv_);
    reserve_within(out_.vertices, base_count_, vertex_limit_);
    out_.vertices.resize(base_count_);
    uv_map_.emplace(options_.layout);
    const glm::mat3& nmat = transform_.normal_matrix();
    const BoxProjection* box = options_.box_projection ? &*options_.box_projection : nullptr;
    // A mesh that passed MeshClusters::build has finite positions and normals that normalise: an
    // unmoved one takes its unit normals from there and skips the position checks.
    const bool prevalidated = clusters_ && !moved_;
    const uv_detail::LookupPass pass{world_,
                                     prevalidated ? clusters_->unit_normals().data() : mesh_.normals.data(),
                                     moved_ ? &nmat : nullptr,
                                     prevalidated,
                                     s_.used.data(),
                                     eye_,
                                     box,
                                     &*uv_map_,
                                     s_.lookup.data(),
                                     out_.vertices.data(),
                                     as_refined_};
    s_.pool.run(tasks_, [&](size_t k) {
      const Range r = task_range(k, tasks_, nv_);
      VertexTask& task = s_.vertex_tasks[k];
      uint32_t next = task.first_output;
      for (size_t b = r.begin; b < r.end; b += kPollBlock) {
        if (stop_.poll()) return;
        const size_t end = std::min(r.end, b + kPollBlock);
        const uv_detail::LookupFailure f = simd_ ? uv_detail::lookup_vertices(pass, b, end, next)
                                                 : uv_detail::lookup_vertices_scalar(pass, b, end, next);
        if (f.vertex != kNoElement) {
          task.fail(f.vertex, f.what);
          return;
        }
      }
    });
    if (stop_.raised()) return cancelled();
    for (const VertexTask& task : s_.vertex_tasks)
      if (task.bad_vertex != kNoElement)
        return fail(Error{vertex_error(task.bad_vertex, task.what), ErrorKind::InvalidInput});
    return ok_status();
  }

  // Pass 4, per kept triangle: the fast path for one-face triangles, subdivision and clipping for
  // the rest. Vertices they make are numbered from base_count within their task, moved into place
  // by the merge. Every vertex and index is counted against the limits as it is added.
  Status emit_triangles() {
    const UvVertex* shared = out_.vertices.data();
    const uint32_t* idx = mesh_.indices.data();
    const bool fast = options_.fast_path;
    SharedCount vertex_count(vertex_limit_, base_count_, s_.pool.threads());
    SharedCount index_count(index_limit_, 0, s_.pool.threads());
    PassLimits pass_limits{vertex_count, index_count, stop_};
    s_.pool.run(tasks_, [&](size_t k) {
      ChunkOutput& c = s_.chunks[k];
      TriangleEmitter emit(options_, eye_, *uv_map_, static_cast<uint32_t>(base_count_), c, pass_limits);
      auto corner = [&](const VertexLookup& l) {
        const UvVertex& sv = shared[l.output];
        return Corner{sv.position, sv.normal, l.unit, l.face, l.output};
      };
      for (size_t j = 0; j < c.kept_count; ++j) {
        const uint32_t t = c.kept[j];
        const VertexLookup& a = s_.lookup[idx[3 * t]];
        const VertexLookup& b = s_.lookup[idx[3 * t + 1]];
        const VertexLookup& d = s_.lookup[idx[3 * t + 2]];
        // The one-face fast path on the compact records, without building corners: one face and every
        // edge within the angle limit, as TriangleEmitter::triangle would decide.
        uint32_t work = 1;
        if (fast && a.face == b.face && b.face == d.face && emit.edges_within_limit(a.unit, b.unit, d.unit)) {
          ++c.stats.single_face;
          emit.add_triangle(a.face, a.output, b.output, d.output);
        } else {
          emit.triangle(corner(a), corner(b), corner(d));
          work = kClipWork;
        }
        if (emit.tick(work)) {
          if (c.over != ChunkOutput::Over::None) c.over_triangle = t;
          return;
        }
      }
    });
    // The first task (in mesh order) that crossed a limit names it; failing that, a stop is a cancel.
    for (const ChunkOutput& c : s_.chunks) {
      const std::string where = "triangle " + std::to_string(c.over_triangle);
      if (c.over == ChunkOutput::Over::Vertices) return over_vertices(c.over_reached, where);
      if (c.over == ChunkOutput::Over::Indices) return over_indices(c.over_reached, where);
    }
    if (stop_.raised()) return cancelled();
    return ok_status();
  }

  // Merge in task order: extra vertices behind the shared ones, indices grouped by face. The exact
  // totals are checked once more: with several threads, tasks may each stay under the limit with
  // counts they had not yet published.
  Status merge() {
    size_t total_vertices = base_count_;
    for (ChunkOutput& c : s_.chunks) {
      c.extra_at = total_vertices;
      total_vertices += c.extra.size();
    }
    std::array<size_t, 6> face_at{};
    total_indices_ = 0;
    for (size_t f = 0; f < 6; ++f) {
      face_at[f] = total_indices_;
      size_t n = 0;
      for (const ChunkOutput& c : s_.chunks) n += c.face_indices[f].size();
      out_.faces[f] = FaceRange{static_cast<uint32_t>(total_indices_), static_cast<uint32_t>(n)};
      out_.stats.triangles_per_face[f] = n / 3;
      total_indices_ += n;
    }
    if (total_vertices > vertex_limit_) return over_vertices(total_vertices, "the merge");
    if (total_indices_ > index_limit_) return over_indices(total_indices_, "the merge");
    reserve_within(out_.vertices, total_vertices, vertex_limit_);
    reserve_within(out_.indices, total_indices_, index_limit_);
    out_.vertices.resize(total_vertices);
    out_.indices.resize(total_indices_);
    for (ChunkOutput& c : s_.chunks)
      for (size_t f = 0; f < 6; ++f) {
        c.index_at[f] = face_at[f];
        face_at[f] += c.face_indices[f].size();
      }
    s_.pool.run(tasks_, [&](size_t k) { copy_task(s_.chunks[k]); });
    if (stop_.raised()) return cancelled();
    return ok_status();
  }

  // One task's share of the merge, copied in blocks, polling between them: it may be hundreds of
  // megabytes.
  void copy_task(const ChunkOutput& c) {
    for (size_t i = 0; i < c.extra.size(); i += kCopyBlock) {
      if (stop_.poll()) return;
      std::memcpy(out_.vertices.data() + c.extra_at + i, c.extra.data() + i,
                  std::min(kCopyBlock, c.extra.size() - i) * sizeof(UvVertex));
    }
    const uint32_t shift = static_cast<uint32_t>(c.extra_at - base_count_);
    const uint32_t first_extra = static_cast<uint32_t>(base_count_);
    for (size_t f = 0; f < 6; ++f) {
      const std::vector<uint32_t>& list = c.face_indices[f];
      uint32_t* dst = out_.indices.data() + c.index_at[f];
      for (size_t i0 = 0; i0 < list.size(); i0 += kCopyBlock) {
        if (stop_.poll()) return;
        const size_t n = std::min(kCopyBlock, list.size() - i0);
        if (shift == 0) {
          std::memcpy(dst + i0, list.data() + i0, n * sizeof(uint32_t));
        } else {
          for (size_t i = i0; i < i0 + n; ++i) dst[i] = list[i] + (list[i] >= first_extra ? shift : 0u);
        }
      }
    }
  }

  void sum_stats() {
    UvStats& st = out_.stats;
    for (const ChunkOutput& c : s_.chunks) {
      st.outside_view += c.stats.outside_view;
      st.culled += c.stats.culled;
      st.single_face += c.stats.single_face;
      st.clipped += c.stats.clipped;
      st.subdivided += c.stats.subdivided;
      st.depth_limited += c.stats.depth_limited;
      st.clusters_skipped += c.clusters_skipped;
    }
    st.clusters = cluster_count_;
    st.triangles_out = total_indices_ / 3;
    if (as_refined_) {  // the refined path's stats: its passes ran without clusters
      st.refined = nt_ - st.outside_view - st.culled;
      st.refine_proven = st.refined;
      st.clusters = st.clusters_skipped = 0;
    }
  }

  UvGenerator::Scratch& s_;
  const Mesh& mesh_;
  const ObjectTransform& transform_;
  const glm::vec3 eye_;
  const UvOptions& options_;
  UvBuffer& out_;
  const UvLimits& limits_;
  const MeshClusters* const clusters_;
  const bool simd_, as_refined_;
  StopFlag stop_;
  const size_t vertex_limit_, index_limit_;
  // Set by the passes, in order.
  size_t nv_ = 0, nt_ = 0, tasks_ = 1;
  const MeshCluster* cluster_list_ = nullptr;
  size_t cluster_count_ = 0;
  bool moved_ = false;
  const glm::vec3* world_ = nullptr;
  const ViewPyramid* view_ = nullptr;
  std::optional<ClusterCuller> culler_;
  size_t base_count_ = 0;
  std::optional<AtlasUvMap> uv_map_;
  size_t total_indices_ = 0;
};

}  // namespace

UvGenerator::UvGenerator(unsigned threads) : scratch_(std::make_unique<Scratch>(threads)) {}
UvGenerator::~UvGenerator() = default;
UvGenerator::UvGenerator(UvGenerator&&) noexcept = default;
UvGenerator& UvGenerator::operator=(UvGenerator&&) noexcept = default;
unsigned UvGenerator::threads() const { return scratch_->pool.threads(); }
const char* UvGenerator::simd_target() { return uv_detail::lookup_simd_target(); }

Status UvGenerator::generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                             const UvOptions& options, UvBuffer& out, const UvLimits& limits,
                             const MeshClusters* clusters) {
  return generate(mesh, transform, eye, options, out, limits, clusters, Route::Full);
}

Status UvGenerator::generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                             const UvOptions& options, UvBuffer& out, const UvLimits& limits,
                             const MeshClusters* clusters, Route route) {
  GenerateCall call(*scratch_, mesh, transform, eye, options, out, limits, clusters, simd_, route == Route::AsRefined);
  if (Status st = call.validate(); !st) return st;
  if (options.max_direction_error > 0.0f && route == Route::Full) {
    std::optional<Status> refined = generate_refined(mesh, transform, eye, options, out, limits, clusters);
    if (refined) return *refined;
    if (Status st = call.validate(); !st) return st;  // refinement gave up: the passes speak
  }
  return call.run();
}

// Whether every cluster is either culled whole or fine enough for the refinement bound (filling
// scratch.refine.cluster_within): then refinement would take every kept triangle whole.
bool UvGenerator::clusters_within_bound(const MeshClusters& clusters, const ObjectTransform& transform, glm::vec3 eye,
                                        const UvOptions& options) {
  uv_detail::RefineScratch& r = scratch_->refine;
  const uv_detail::ClusterRefineBound bound(transform, eye, uv_detail::refine_bound_radians(options),
                                            options.box_projection.has_value());
  const ClusterCuller culler(transform, eye, options.view_culling ? &*options.view_culling : nullptr,
                             options.cull_backfaces);
  r.cluster_within.resize(clusters.clusters().size());
  bool all = true;
  for (size_t k = 0; k < clusters.clusters().size(); ++k) {
    // A cluster culled whole needs no bound (and refinement culls its triangles one by one).
    const MeshCluster& c = clusters.clusters()[k];
    const ClusterCuller::Verdict v = culler.test(c);
    const bool culled = v == ClusterCuller::Verdict::OutsideView || v == ClusterCuller::Verdict::FacesAway;
    r.cluster_within[k] = !culled && bound.within(c) ? 1 : 0;
    all = all && (culled || r.cluster_within[k] != 0);
  }
  return all;
}

// Refinement makes a world-space mesh (uv_refine.h) that the passes then take as it is; when it
// gives up (no value), they run on the mesh itself and report what it met.
//
// Where the cluster bound shows that refinement would take every kept triangle whole, the passes
// make its buffer from the mesh itself, with the clusters' culling, normalising normals twice as
// the refined mesh's are (refine_mesh, then the passes); their stats are the refined path's. A limit
// crossed there is left to the refined path, which names it in its own terms.
std::optional<Status> UvGenerator::generate_refined(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                                                    const UvOptions& options, UvBuffer& out, const UvLimits& limits,
                                                    const MeshClusters* clusters) {
  Scratch& s = *scratch_;
  if (clusters && clusters_within_bound(*clusters, transform, eye, options)) {
    const Status st = generate(mesh, transform, eye, options, out, limits, clusters, Route::AsRefined);
    if (st || st.error().kind != ErrorKind::LimitExceeded) return st;
  }
  Result<uv_detail::RefineOutcome> refined =
      uv_detail::refine_mesh(mesh, transform, eye, options, limits, s.refine, clusters);
  if (!refined) {
    out.clear();
    return Status(refined.error());
  }
  if (refined.value() == uv_detail::RefineOutcome::GaveUp) return std::nullopt;
  UvOptions flat = options;
  flat.max_direction_error = 0.0f;
  flat.cull_backfaces = false;  // culled on the mesh triangles already, as the generator culls
  flat.view_culling.reset();
  const size_t refined_triangles = s.refine.mesh.triangle_count();
  if (Status st = generate(s.refine.mesh, ObjectTransform{}, eye, flat, out, limits); !st) return st;
  out.layout = options.layout;
  out.stats.triangles_in = mesh.triangle_count();
  out.stats.refined = refined_triangles;
  out.stats.outside_view = s.refine.outside_view;
  out.stats.culled = s.refine.culled;
  out.stats.refine_proven = s.refine.proven;
  return ok_status();
}

size_t UvGenerator::scratch_bytes() const {
  const Scratch& s = *scratch_;
  auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  size_t n = s.refine.bytes() + bytes(s.world_position) + bytes(s.outside) + bytes(s.used) + bytes(s.lookup) +
             bytes(s.vertex_tasks) + bytes(s.chunks);
  for (const ChunkOutput& c : s.chunks) {
    n += bytes(c.kept) + bytes(c.extra) + bytes(c.stack);
    for (const std::vector<uint32_t>& list : c.face_indices) n += bytes(list);
  }
  return n;
}

}  // namespace envmap
