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

UvGenerator::UvGenerator(unsigned threads) : scratch_(std::make_unique<Scratch>(threads)) {}
UvGenerator::~UvGenerator() = default;
UvGenerator::UvGenerator(UvGenerator&&) noexcept = default;
UvGenerator& UvGenerator::operator=(UvGenerator&&) noexcept = default;
unsigned UvGenerator::threads() const { return scratch_->pool.threads(); }
const char* UvGenerator::simd_target() { return uv_detail::lookup_simd_target(); }

Status UvGenerator::generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                             const UvOptions& options, UvBuffer& out, const UvLimits& limits,
                             const MeshClusters* clusters) {
  // The vectors keep their size between calls and every element is overwritten: resizing to about
  // the same size again costs nothing, where clear() then resize() would zero megabytes per frame.
  out.layout = options.layout;
  out.faces = {};
  out.stats = {};
  auto fail = [&](Error e) -> Status {
    out.clear();
    return e;
  };
  StopFlag stop(limits.cancel);
  auto cancelled = [&] { return fail(Error{"UV generation cancelled", ErrorKind::Cancelled}); };
  if (stop.poll()) return cancelled();
  if (Status s = validate_options(options, eye); !s) return fail(s.error());
  const size_t nv = mesh.positions.size();
  if (mesh.normals.size() != nv)
    return fail(
        Error{"mesh: " + std::to_string(nv) + " positions but " + std::to_string(mesh.normals.size()) + " normals"});
  if (mesh.indices.size() % 3 != 0)
    return fail(Error{"mesh: index count " + std::to_string(mesh.indices.size()) + " is not a multiple of 3"});
  if (nv >= kNoVertex) return fail(Error{"mesh: too many vertices (" + std::to_string(nv) + ")"});
  if (clusters && !clusters->matches(mesh))
    return fail(Error{"mesh clusters were built for another mesh (" + std::to_string(nv) + " vertices, " +
                      std::to_string(mesh.triangle_count()) + " triangles here)"});
  // Output vertices are addressed by 32-bit indices: that caps the count whatever the caller allows.
  const size_t vertex_limit = std::min(limits.max_vertices, size_t{kNoVertex} - 1);
  // FaceRange holds 32-bit index offsets: the same for indices.
  const size_t index_limit = std::min<size_t>(limits.max_indices, UINT32_MAX);
  auto over_vertices = [&](size_t reached, const std::string& where) {
    return fail(limit_error(limits.max_vertices < kNoVertex ? "max_vertices" : "32-bit vertex indices", vertex_limit,
                            "vertices", reached, where));
  };
  auto over_indices = [&](size_t reached, const std::string& where) {
    return fail(limit_error(limits.max_indices <= UINT32_MAX ? "max_indices" : "32-bit index ranges", index_limit,
                            "indices", reached, where));
  };

  Scratch& s = *scratch_;
  const size_t nt = mesh.triangle_count();
  // Refinement makes a world-space mesh (uv_refine.h) that the passes below then take as it is; when
  // it gives up, they run on the mesh itself and report what it met.
  if (options.max_direction_error > 0.0f) {
    Result<uv_detail::RefineOutcome> refined = uv_detail::refine_mesh(mesh, transform, eye, options, limits, s.refine);
    if (!refined) return fail(refined.error());
    if (refined.value() == uv_detail::RefineOutcome::Refined) {
      UvOptions flat = options;
      flat.max_direction_error = 0.0f;
      flat.cull_backfaces = false;  // culled on the mesh triangles already, as the generator culls
      flat.view_culling.reset();
      const size_t refined_triangles = s.refine.mesh.triangle_count();
      if (Status st = generate(s.refine.mesh, ObjectTransform{}, eye, flat, out, limits); !st) return st;
      out.layout = options.layout;
      out.stats.triangles_in = nt;
      out.stats.refined = refined_triangles;
      out.stats.outside_view = s.refine.outside_view;
      out.stats.culled = s.refine.culled;
      return ok_status();
    }
  }
  out.stats.triangles_in = nt;
  const size_t tasks = s.pool.threads() == 1 ? 1 : std::clamp<size_t>(nt / kTrianglesPerTask, 1, 4 * s.pool.threads());
  // With clusters, triangle tasks are runs of whole clusters (one task's triangles, as before, a
  // contiguous range in mesh order, so the merge gives the same buffer).
  const MeshCluster* cluster_list = clusters ? clusters->clusters().data() : nullptr;
  const size_t cluster_count = clusters ? clusters->clusters().size() : 0;
  auto triangle_task = [&](size_t k) -> Range {
    if (!clusters) return task_range(k, tasks, nt);
    const Range c = task_range(k, tasks, cluster_count);
    return {c.begin < cluster_count ? cluster_list[c.begin].first_triangle : nt,
            c.end < cluster_count ? cluster_list[c.end].first_triangle : nt};
  };
  s.vertex_tasks.assign(tasks, VertexTask{});
  s.chunks.resize(tasks);
  for (ChunkOutput& c : s.chunks) c.reset();

  // Pass 1, per vertex: world positions (culling needs them before anything else; an identity
  // transform uses the mesh's own array) and which view planes they are outside of. Nothing to do
  // for an identity transform without view culling. Positions are checked in pass 3, which reads
  // every vertex anyway: culling a triangle with a non-finite corner is harmless, as the error
  // then discards the buffer.
  const glm::mat4& model = transform.model();
  const bool moved = !transform.is_identity();
  if (moved) s.world_position.resize(nv);
  const glm::vec3* world = moved ? s.world_position.data() : mesh.positions.data();
  const ViewPyramid* view = options.view_culling ? &*options.view_culling : nullptr;
  if (view) s.outside.resize(nv);
  s.used.assign(nv, 0);
  if (moved || view)
    s.pool.run(tasks, [&](size_t k) {
      const Range r = task_range(k, tasks, nv);
      for (size_t b = r.begin; b < r.end; b += kPollBlock) {
        if (stop.poll()) return;
        for (size_t v = b, e = std::min(r.end, b + kPollBlock); v < e; ++v) {
          if (moved) s.world_position[v] = glm::vec3(model * glm::vec4(mesh.positions[v], 1.0f));
          if (view) s.outside[v] = outside_planes(*view, world[v]);
        }
      }
    });
  if (stop.raised()) return cancelled();

  // Pass 2, per triangle: index checks, culling, and which vertices the kept triangles use. With
  // clusters, a cluster outside the view or facing away is dropped whole first.
  const uint32_t* idx = mesh.indices.data();
  const std::optional<ClusterCuller> culler =
      clusters ? std::optional<ClusterCuller>(std::in_place, transform, eye, view, options.cull_backfaces)
               : std::nullopt;
  s.pool.run(tasks, [&](size_t k) {
    // Locals, not captures: the byte stores into `used` may alias anything, so captured values
    // would be reloaded from memory on every triangle.
    const uint32_t* const ix = idx;
    const glm::vec3* const pos = world;
    const uint8_t* const outside = view ? s.outside.data() : nullptr;
    uint8_t* const used = s.used.data();
    const bool cull_backfaces = options.cull_backfaces;
    const glm::vec3 e = eye;
    const uint32_t n = static_cast<uint32_t>(nv);
    const Range r = triangle_task(k);
    ChunkOutput& c = s.chunks[k];
    if (c.kept.size() < r.end - r.begin) c.kept.resize(r.end - r.begin);
    uint32_t* const kept = c.kept.data();
    size_t kept_count = 0;
    uint64_t outside_view = 0, culled = 0, clusters_skipped = 0;
    // The per-triangle tests over [b, end); false at a bad index (recorded). `cull` off skips the
    // back-face test (a cluster found facing the eye).
    auto visit = [&](size_t b, size_t end, bool cull) {
      // Copied into locals here too: captured by reference, they would be reloaded and stored
      // around every byte store (measured: twice as slow).
      const uint32_t* const ixl = ix;
      const glm::vec3* const posl = pos;
      const uint8_t* const outl = outside;
      uint8_t* const usedl = used;
      uint32_t* const keptl = kept;
      const glm::vec3 el = e;
      const uint32_t nl = n;
      size_t kept_n = kept_count;
      uint64_t outside_n = outside_view, culled_n = culled;
      bool ok = true;
      for (size_t t = b; t < end; ++t) {
        const uint32_t i0 = ixl[3 * t], i1 = ixl[3 * t + 1], i2 = ixl[3 * t + 2];
        if (i0 >= nl || i1 >= nl || i2 >= nl) {
          c.first_bad_triangle = t;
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
      kept_count = kept_n;
      outside_view = outside_n;
      culled = culled_n;
      return ok;
    };
    if (culler) {
      const Range cr = task_range(k, tasks, cluster_count);
      size_t since_poll = 0;
      for (size_t j = cr.begin; j < cr.end; ++j) {
        if ((since_poll += kMaxClusterTriangles) >= kPollBlock) {
          since_poll = 0;
          if (stop.poll()) return;
        }
        const MeshCluster& cl = cluster_list[j];
        const size_t first = cl.first_triangle, end = first + cl.triangle_count;
        switch (culler->test(cl)) {
          case ClusterCuller::Verdict::Visit:
            if (!visit(first, end, cull_backfaces)) return;
            continue;
          case ClusterCuller::Verdict::FacesEye:
            if (!visit(first, end, false)) return;
            continue;
          case ClusterCuller::Verdict::OutsideView: outside_view += cl.triangle_count; break;
          case ClusterCuller::Verdict::FacesAway:
            // Counted as the per-triangle tests would: those wholly outside one view plane first.
            if (outside) {
              for (size_t t = first; t < end; ++t) {
                const uint32_t i0 = ix[3 * t], i1 = ix[3 * t + 1], i2 = ix[3 * t + 2];
                const bool out_of_view = i0 < n && i1 < n && i2 < n && (outside[i0] & outside[i1] & outside[i2]) != 0;
                ++(out_of_view ? outside_view : culled);
              }
            } else {
              culled += cl.triangle_count;
            }
            break;
        }
        ++clusters_skipped;
      }
    } else {
      for (size_t b = r.begin; b < r.end; b += kPollBlock) {
        if (stop.poll()) return;
        if (!visit(b, std::min(r.end, b + kPollBlock), cull_backfaces)) break;
      }
    }
    c.kept_count = kept_count;
    c.stats.outside_view = outside_view;
    c.stats.culled = culled;
    c.clusters_skipped = clusters_skipped;
  });
  if (stop.raised()) return cancelled();
  for (const ChunkOutput& c : s.chunks)
    if (c.first_bad_triangle != kNoElement) {
      const size_t t = c.first_bad_triangle;
      const uint32_t i0 = idx[3 * t], i1 = idx[3 * t + 1], i2 = idx[3 * t + 2];
      const uint32_t bad = i0 >= nv ? i0 : (i1 >= nv ? i1 : i2);
      return fail(Error{"triangle " + std::to_string(t) + ": index " + std::to_string(bad) +
                        " out of range (mesh has " + std::to_string(nv) + " vertices)"});
    }

  // Pass 3, per used vertex: one reflection however many triangles share it (and, for every
  // vertex, the position check). Output vertices keep the mesh's order: each task counts its used
  // vertices first, so it knows where its own start.
  s.pool.run(tasks, [&](size_t k) {
    const Range r = task_range(k, tasks, nv);
    size_t n = 0;
    for (size_t b = r.begin; b < r.end; b += kPollBlock) {
      if (stop.poll()) return;
      for (size_t v = b, e = std::min(r.end, b + kPollBlock); v < e; ++v) n += s.used[v];
    }
    s.vertex_tasks[k].used = n;
  });
  if (stop.raised()) return cancelled();
  size_t base_count = 0;
  for (VertexTask& task : s.vertex_tasks) {
    task.first_output = static_cast<uint32_t>(base_count);
    base_count += task.used;
  }
  // The shared vertices alone may be too many: refused before the buffer is sized for them, naming
  // the used vertex that crosses the limit.
  if (base_count > vertex_limit) {
    size_t v = 0;
    for (size_t count = 0; count <= vertex_limit; ++v) count += s.used[v];
    return over_vertices(vertex_limit + 1, "mesh vertex " + std::to_string(v - 1) + "; the kept triangles use " +
                                               std::to_string(base_count) + " mesh vertices");
  }
  s.lookup.resize(nv);
  reserve_within(out.vertices, base_count, vertex_limit);
  out.vertices.resize(base_count);
  const AtlasUvMap uv_map(options.layout);
  const glm::mat3& nmat = transform.normal_matrix();
  const BoxProjection* box = options.box_projection ? &*options.box_projection : nullptr;
  // A mesh that passed MeshClusters::build has finite positions and normals that normalise: an
  // unmoved one takes its unit normals from there and skips the position checks.
  const bool prevalidated = clusters && !moved;
  const uv_detail::LookupPass pass{world,
                                   prevalidated ? clusters->unit_normals().data() : mesh.normals.data(),
                                   moved ? &nmat : nullptr,
                                   prevalidated,
                                   s.used.data(),
                                   eye,
                                   box,
                                   &uv_map,
                                   s.lookup.data(),
                                   out.vertices.data()};
  s.pool.run(tasks, [&](size_t k) {
    const Range r = task_range(k, tasks, nv);
    VertexTask& task = s.vertex_tasks[k];
    uint32_t next = task.first_output;
    for (size_t b = r.begin; b < r.end; b += kPollBlock) {
      if (stop.poll()) return;
      const size_t end = std::min(r.end, b + kPollBlock);
      const uv_detail::LookupFailure f = simd_ ? uv_detail::lookup_vertices(pass, b, end, next)
                                               : uv_detail::lookup_vertices_scalar(pass, b, end, next);
      if (f.vertex != kNoElement) {
        task.fail(f.vertex, f.what);
        return;
      }
    }
  });
  if (stop.raised()) return cancelled();
  for (const VertexTask& task : s.vertex_tasks)
    if (task.bad_vertex != kNoElement)
      return fail(Error{vertex_error(task.bad_vertex, task.what), ErrorKind::InvalidInput});

  // Pass 4, per kept triangle: the fast path for one-face triangles, subdivision and clipping for
  // the rest. Vertices they make are numbered from base_count within their task, moved into place
  // by the merge below. Every vertex and index is counted against the limits as it is added.
  const UvVertex* shared = out.vertices.data();
  const bool fast = options.fast_path;
  SharedCount vertex_count(vertex_limit, base_count, s.pool.threads());
  SharedCount index_count(index_limit, 0, s.pool.threads());
  PassLimits pass_limits{vertex_count, index_count, stop};
  s.pool.run(tasks, [&](size_t k) {
    ChunkOutput& c = s.chunks[k];
    TriangleEmitter emit(options, eye, uv_map, static_cast<uint32_t>(base_count), c, pass_limits);
    auto corner = [&](const VertexLookup& l) {
      const UvVertex& sv = shared[l.output];
      return Corner{sv.position, sv.normal, l.unit, l.face, l.output};
    };
    for (size_t j = 0; j < c.kept_count; ++j) {
      const uint32_t t = c.kept[j];
      const VertexLookup& a = s.lookup[idx[3 * t]];
      const VertexLookup& b = s.lookup[idx[3 * t + 1]];
      const VertexLookup& d = s.lookup[idx[3 * t + 2]];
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
  for (const ChunkOutput& c : s.chunks) {
    const std::string where = "triangle " + std::to_string(c.over_triangle);
    if (c.over == ChunkOutput::Over::Vertices) return over_vertices(c.over_reached, where);
    if (c.over == ChunkOutput::Over::Indices) return over_indices(c.over_reached, where);
  }
  if (stop.raised()) return cancelled();

  // Merge in task order: extra vertices behind the shared ones, indices grouped by face. The exact
  // totals are checked once more: with several threads, tasks may each stay under the limit with
  // counts they had not yet published.
  size_t total_vertices = base_count;
  for (ChunkOutput& c : s.chunks) {
    c.extra_at = total_vertices;
    total_vertices += c.extra.size();
  }
  std::array<size_t, 6> face_at{};
  size_t total_indices = 0;
  for (int f = 0; f < 6; ++f) {
    face_at[static_cast<size_t>(f)] = total_indices;
    size_t n = 0;
    for (const ChunkOutput& c : s.chunks) n += c.face_indices[static_cast<size_t>(f)].size();
    out.faces[static_cast<size_t>(f)] = FaceRange{static_cast<uint32_t>(total_indices), static_cast<uint32_t>(n)};
    out.stats.triangles_per_face[static_cast<size_t>(f)] = n / 3;
    total_indices += n;
  }
  if (total_vertices > vertex_limit) return over_vertices(total_vertices, "the merge");
  if (total_indices > index_limit) return over_indices(total_indices, "the merge");
  reserve_within(out.vertices, total_vertices, vertex_limit);
  reserve_within(out.indices, total_indices, index_limit);
  out.vertices.resize(total_vertices);
  out.indices.resize(total_indices);
  for (ChunkOutput& c : s.chunks)
    for (size_t f = 0; f < 6; ++f) {
      c.index_at[f] = face_at[f];
      face_at[f] += c.face_indices[f].size();
    }
  s.pool.run(tasks, [&](size_t k) {
    const ChunkOutput& c = s.chunks[k];
    // Copied in blocks, polling between them: one task's share may be hundreds of megabytes.
    for (size_t i = 0; i < c.extra.size(); i += kCopyBlock) {
      if (stop.poll()) return;
      std::memcpy(out.vertices.data() + c.extra_at + i, c.extra.data() + i,
                  std::min(kCopyBlock, c.extra.size() - i) * sizeof(UvVertex));
    }
    const uint32_t shift = static_cast<uint32_t>(c.extra_at - base_count);
    const uint32_t first_extra = static_cast<uint32_t>(base_count);
    for (size_t f = 0; f < 6; ++f) {
      const std::vector<uint32_t>& list = c.face_indices[f];
      uint32_t* dst = out.indices.data() + c.index_at[f];
      for (size_t i0 = 0; i0 < list.size(); i0 += kCopyBlock) {
        if (stop.poll()) return;
        const size_t n = std::min(kCopyBlock, list.size() - i0);
        if (shift == 0) {
          std::memcpy(dst + i0, list.data() + i0, n * sizeof(uint32_t));
        } else {
          for (size_t i = i0; i < i0 + n; ++i) dst[i] = list[i] + (list[i] >= first_extra ? shift : 0u);
        }
      }
    }
  });
  if (stop.raised()) return cancelled();
  for (const ChunkOutput& c : s.chunks) {
    out.stats.outside_view += c.stats.outside_view;
    out.stats.culled += c.stats.culled;
    out.stats.single_face += c.stats.single_face;
    out.stats.clipped += c.stats.clipped;
    out.stats.subdivided += c.stats.subdivided;
    out.stats.depth_limited += c.stats.depth_limited;
    out.stats.clusters_skipped += c.clusters_skipped;
  }
  out.stats.clusters = cluster_count;
  out.stats.triangles_out = total_indices / 3;
  return ok_status();
}

void UvGenerator::release_scratch() {
  Scratch& s = *scratch_;
  // Swapped with empty vectors: clear() and shrink_to_fit() would leave the freeing to the library.
  std::vector<glm::vec3>().swap(s.world_position);
  std::vector<uint8_t>().swap(s.outside);
  std::vector<uint8_t>().swap(s.used);
  std::vector<VertexLookup>().swap(s.lookup);
  std::vector<VertexTask>().swap(s.vertex_tasks);
  std::vector<ChunkOutput>().swap(s.chunks);
  s.refine = uv_detail::RefineScratch{};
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
