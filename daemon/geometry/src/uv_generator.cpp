#include "geometry/uv_generator.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include "geometry/vector_util.h"
#include "geometry/worker_pool.h"
#include "uv_emitter.h"

namespace envmap {
namespace {

using uv_detail::AtlasUvMap;
using uv_detail::ChunkOutput;
using uv_detail::Corner;
using uv_detail::kNoElement;
using uv_detail::kNoVertex;
using uv_detail::TriangleEmitter;

constexpr int kMaxDepthCap = 8;
// Below this many triangles per task the wake-ups cost more than the split saves.
constexpr size_t kTrianglesPerTask = 16384;

std::string vertex_error(size_t v, const char* what) { return "vertex " + std::to_string(v) + ": " + what; }

// [begin, end) of task k of `tasks` over n elements.
struct Range {
  size_t begin, end;
};
Range task_range(size_t k, size_t tasks, size_t n) { return {n * k / tasks, n * (k + 1) / tasks}; }

// The first failure a vertex task found; tasks cover ascending ranges, so the lowest task's is the
// mesh's first.
struct VertexTask {
  size_t used = 0;                 // vertices of kept triangles in the range
  uint32_t first_output = 0;       // output index of the range's first used vertex
  size_t bad_vertex = kNoElement;
  const char* what = nullptr;
  void fail(size_t v, const char* why) {
    if (bad_vertex == kNoElement) {
      bad_vertex = v;
      what = why;
    }
  }
};

// What the triangle pass needs of a used vertex, in one 20-byte record: the fast path reads three.
struct VertexLookup {
  glm::vec3 unit;   // the lookup direction
  uint32_t output;  // its output vertex
  CubeFace face;    // the face of `unit`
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
  std::vector<ChunkOutput> chunks;        // per triangle task
};

UvGenerator::UvGenerator(unsigned threads) : scratch_(std::make_unique<Scratch>(threads)) {}
UvGenerator::~UvGenerator() = default;
UvGenerator::UvGenerator(UvGenerator&&) noexcept = default;
UvGenerator& UvGenerator::operator=(UvGenerator&&) noexcept = default;
unsigned UvGenerator::threads() const { return scratch_->pool.threads(); }

Status UvGenerator::generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                             const UvOptions& options, UvBuffer& out) {
  // The vectors keep their size between calls and every element is overwritten: resizing to about
  // the same size again costs nothing, where clear() then resize() would zero megabytes per frame.
  out.layout = options.layout;
  out.faces = {};
  out.stats = {};
  auto fail = [&](Error e) -> Status {
    out.clear();
    return e;
  };
  if (Status s = validate_options(options, eye); !s) return fail(s.error());
  const size_t nv = mesh.positions.size();
  if (mesh.normals.size() != nv)
    return fail(Error{"mesh: " + std::to_string(nv) + " positions but " + std::to_string(mesh.normals.size()) + " normals"});
  if (mesh.indices.size() % 3 != 0)
    return fail(Error{"mesh: index count " + std::to_string(mesh.indices.size()) + " is not a multiple of 3"});
  if (nv >= kNoVertex) return fail(Error{"mesh: too many vertices (" + std::to_string(nv) + ")"});

  Scratch& s = *scratch_;
  const size_t nt = mesh.triangle_count();
  out.stats.triangles_in = nt;
  const size_t tasks = s.pool.threads() == 1 ? 1 : std::clamp<size_t>(nt / kTrianglesPerTask, 1, 4 * s.pool.threads());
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
      for (size_t v = r.begin; v < r.end; ++v) {
        if (moved) s.world_position[v] = glm::vec3(model * glm::vec4(mesh.positions[v], 1.0f));
        if (view) s.outside[v] = outside_planes(*view, world[v]);
      }
    });

  // Pass 2, per triangle: index checks, culling, and which vertices the kept triangles use.
  const uint32_t* idx = mesh.indices.data();
  s.pool.run(tasks, [&](size_t k) {
    // Locals, not captures: the byte stores into `used` may alias anything, so captured values
    // would be reloaded from memory on every triangle.
    const uint32_t* const ix = idx;
    const glm::vec3* const pos = world;
    const uint8_t* const outside = view ? s.outside.data() : nullptr;
    uint8_t* const used = s.used.data();
    const bool cull = options.cull_backfaces;
    const glm::vec3 e = eye;
    const uint32_t n = static_cast<uint32_t>(nv);
    const Range r = task_range(k, tasks, nt);
    ChunkOutput& c = s.chunks[k];
    if (c.kept.size() < r.end - r.begin) c.kept.resize(r.end - r.begin);
    uint32_t* const kept = c.kept.data();
    size_t kept_count = 0;
    uint64_t outside_view = 0, culled = 0;
    for (size_t t = r.begin; t < r.end; ++t) {
      const uint32_t i0 = ix[3 * t], i1 = ix[3 * t + 1], i2 = ix[3 * t + 2];
      if (i0 >= n || i1 >= n || i2 >= n) {
        c.first_bad_triangle = t;
        break;
      }
      if (outside && (outside[i0] & outside[i1] & outside[i2]) != 0) {
        ++outside_view;
        continue;
      }
      if (cull) {
        const glm::vec3 p0 = pos[i0];
        const glm::vec3 g = glm::cross(pos[i1] - p0, pos[i2] - p0);
        if (!(glm::dot(g, e - p0) > 0.0f)) {
          ++culled;
          continue;
        }
      }
      kept[kept_count++] = static_cast<uint32_t>(t);
      // Tasks share vertices at their borders; they all store the same value.
      for (uint32_t i : {i0, i1, i2}) std::atomic_ref<uint8_t>(used[i]).store(1, std::memory_order_relaxed);
    }
    c.kept_count = kept_count;
    c.stats.outside_view = outside_view;
    c.stats.culled = culled;
  });
  for (const ChunkOutput& c : s.chunks)
    if (c.first_bad_triangle != kNoElement) {
      const size_t t = c.first_bad_triangle;
      const uint32_t i0 = idx[3 * t], i1 = idx[3 * t + 1], i2 = idx[3 * t + 2];
      const uint32_t bad = i0 >= nv ? i0 : (i1 >= nv ? i1 : i2);
      return fail(Error{"triangle " + std::to_string(t) + ": index " + std::to_string(bad) + " out of range (mesh has " +
                        std::to_string(nv) + " vertices)"});
    }

  // Pass 3, per used vertex: one reflection however many triangles share it (and, for every
  // vertex, the position check). Output vertices keep the mesh's order: each task counts its used
  // vertices first, so it knows where its own start.
  s.pool.run(tasks, [&](size_t k) {
    const Range r = task_range(k, tasks, nv);
    size_t n = 0;
    for (size_t v = r.begin; v < r.end; ++v) n += s.used[v];
    s.vertex_tasks[k].used = n;
  });
  size_t base_count = 0;
  for (VertexTask& task : s.vertex_tasks) {
    task.first_output = static_cast<uint32_t>(base_count);
    base_count += task.used;
  }
  s.lookup.resize(nv);
  out.vertices.resize(base_count);
  const AtlasUvMap uv_map(options.layout);
  const glm::mat3& nmat = transform.normal_matrix();
  const BoxProjection* box = options.box_projection ? &*options.box_projection : nullptr;
  s.pool.run(tasks, [&](size_t k) {
    const uint8_t* const used = s.used.data();
    const glm::vec3* const pos = world;
    const glm::vec3* const normals = mesh.normals.data();
    VertexLookup* const lookup = s.lookup.data();
    UvVertex* const vertices = out.vertices.data();
    const glm::vec3 e = eye;
    const Range r = task_range(k, tasks, nv);
    VertexTask& task = s.vertex_tasks[k];
    uint32_t next = task.first_output;
    for (size_t v = r.begin; v < r.end; ++v) {
      if (!finite(pos[v])) {
        task.fail(v, "position is not finite (after the object transform)");
        return;
      }
      if (!used[v]) continue;
      const glm::vec3 n_obj = normals[v];
      if (!finite(n_obj)) {
        task.fail(v, "normal is not finite");
        return;
      }
      glm::vec3 n;
      if (!safe_normalize(moved ? nmat * n_obj : n_obj, n)) {
        task.fail(v, "normal is zero");
        return;
      }
      glm::vec3 unit;
      if (!lookup_direction(pos[v], n, e, box, unit)) {
        task.fail(v, "the eye coincides with the vertex; its reflection is undefined");
        return;
      }
      const CubeFace f = select_face(unit);
      lookup[v] = VertexLookup{unit, next, f};
      vertices[next++] = uv_map.vertex(f, pos[v], n, unit);
    }
  });
  for (const VertexTask& task : s.vertex_tasks)
    if (task.bad_vertex != kNoElement) return fail(Error{vertex_error(task.bad_vertex, task.what)});

  // Pass 4, per kept triangle: the fast path for one-face triangles, subdivision and clipping for
  // the rest. Vertices they make are numbered from base_count within their task, moved into place
  // by the merge below.
  const UvVertex* shared = out.vertices.data();
  const bool fast = options.fast_path;
  s.pool.run(tasks, [&](size_t k) {
    ChunkOutput& c = s.chunks[k];
    TriangleEmitter emit(options, eye, uv_map, static_cast<uint32_t>(base_count), c);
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
      if (fast && a.face == b.face && b.face == d.face && emit.edges_within_limit(a.unit, b.unit, d.unit)) {
        ++c.stats.single_face;
        emit.add_triangle(a.face, a.output, b.output, d.output);
      } else {
        emit.triangle(corner(a), corner(b), corner(d));
      }
    }
  });

  // Merge in task order: extra vertices behind the shared ones, indices grouped by face.
  size_t total_vertices = base_count;
  for (ChunkOutput& c : s.chunks) {
    c.extra_at = total_vertices;
    total_vertices += c.extra.size();
  }
  if (total_vertices >= kNoVertex) return fail(Error{"UV buffer: too many vertices (" + std::to_string(total_vertices) + ")"});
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
  out.vertices.resize(total_vertices);
  out.indices.resize(total_indices);
  for (ChunkOutput& c : s.chunks)
    for (size_t f = 0; f < 6; ++f) {
      c.index_at[f] = face_at[f];
      face_at[f] += c.face_indices[f].size();
    }
  s.pool.run(tasks, [&](size_t k) {
    const ChunkOutput& c = s.chunks[k];
    if (!c.extra.empty()) std::memcpy(out.vertices.data() + c.extra_at, c.extra.data(), c.extra.size() * sizeof(UvVertex));
    const uint32_t shift = static_cast<uint32_t>(c.extra_at - base_count);
    const uint32_t first_extra = static_cast<uint32_t>(base_count);
    for (size_t f = 0; f < 6; ++f) {
      const std::vector<uint32_t>& list = c.face_indices[f];
      uint32_t* dst = out.indices.data() + c.index_at[f];
      if (shift == 0) {
        if (!list.empty()) std::memcpy(dst, list.data(), list.size() * sizeof(uint32_t));
      } else {
        for (size_t i = 0; i < list.size(); ++i) dst[i] = list[i] + (list[i] >= first_extra ? shift : 0u);
      }
    }
  });
  for (const ChunkOutput& c : s.chunks) {
    out.stats.outside_view += c.stats.outside_view;
    out.stats.culled += c.stats.culled;
    out.stats.single_face += c.stats.single_face;
    out.stats.clipped += c.stats.clipped;
    out.stats.subdivided += c.stats.subdivided;
    out.stats.depth_limited += c.stats.depth_limited;
  }
  out.stats.triangles_out = total_indices / 3;
  return ok_status();
}

}  // namespace envmap
