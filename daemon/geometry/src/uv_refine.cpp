#include "uv_refine.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "geometry/direction_error.h"
#include "geometry/phong_tessellation.h"
#include "geometry/reflection.h"
#include "geometry/vector_util.h"
#include "geometry/view_pyramid.h"
#include "uv_budget.h"
#include "uv_emitter.h"
#include "uv_split_pattern.h"

namespace envmap::uv_detail {
namespace {

constexpr uint32_t kNoSplit = kNoVertex;

// A corner of a sub-triangle: its refined vertex and its exact (dyadic) weights over the mesh triangle.
struct SubCorner {
  uint32_t vertex;
  glm::vec3 bary;
};
using SubTriangle3 = std::array<SubCorner, 3>;

Error limit_error(const char* name, size_t limit, const char* what, size_t reached, size_t triangle) {
  return Error{"UV buffer: more than " + std::string(name) + " = " + std::to_string(limit) + " " + what + " (reached " +
                   std::to_string(reached) + " refining triangle " + std::to_string(triangle) + ")",
               ErrorKind::LimitExceeded};
}

class Refiner {
 public:
  Refiner(const UvOptions& options, glm::vec3 eye, const UvLimits& limits, RefineScratch& s)
      : eye_(eye),
        box_(options.box_projection ? &*options.box_projection : nullptr),
        limits_(limits),
        s_(s),
        bound_(refine_bound_radians(options)),
        vertex_limit_(std::min(limits.max_vertices, size_t{kNoVertex} - 1)),
        index_limit_(std::min<size_t>(limits.max_indices, UINT32_MAX)) {}

  // Refines mesh triangle t, whose corners are refined vertices i[0..2] (the mesh's own indices).
  Status triangle(size_t t, const std::array<uint32_t, 3>& i) {
    corners_ = i;
    stack_.clear();
    stack_.push_back({SubCorner{i[0], {1, 0, 0}}, SubCorner{i[1], {0, 1, 0}}, SubCorner{i[2], {0, 0, 1}}});
    while (!stack_.empty()) {
      if (++work_ % kPollBlock == 0 && stop_requested(limits_.cancel))
        return Error{"UV generation cancelled", ErrorKind::Cancelled};
      const SubTriangle3 c = stack_.back();
      stack_.pop_back();
      std::array<uint32_t, 3> m{};
      int splits = 0;
      for (size_t e = 0; e < 3; ++e) {
        Result<uint32_t> mid = midpoint(c[e], c[(e + 1) % 3], t);
        if (!mid) return mid.error();
        m[e] = mid.value();
        splits += m[e] != kNoSplit ? 1 : 0;
      }
      if (splits == 0) {
        if (Status st = emit(c, t); !st) return st;
        continue;
      }
      split(c, m);
    }
    return ok_status();
  }

  // Counts the used mesh vertices the refined mesh starts from.
  void set_base(size_t used) { used_ = used; }

  // Mesh triangle t whole, as triangle() makes one whose edges all pass.
  Status whole(size_t t, const std::array<uint32_t, 3>& i) {
    if (++work_ % kPollBlock == 0 && stop_requested(limits_.cancel))
      return Error{"UV generation cancelled", ErrorKind::Cancelled};
    return emit({SubCorner{i[0], {1, 0, 0}}, SubCorner{i[1], {0, 1, 0}}, SubCorner{i[2], {0, 0, 1}}}, t);
  }

 private:
  // The midpoint vertex of edge (p, q), or kNoSplit. The decision is a function of the edge alone,
  // computed in the same order with the same bits from either side (surface_midpoint's canonical
  // order, sums that commute exactly), so both triangles of an edge reach it without sharing
  // anything; only a split's new vertex is memoised under the pair of ends, for the triangle across
  // the edge to reuse. A mesh that needs no split (a fine one) then costs no hashing at all.
  Result<uint32_t> midpoint(const SubCorner& p, const SubCorner& q, size_t t) {
    SurfacePoint mid;
    glm::vec3 unit;
    if (!(on_refinement_grid((p.bary + q.bary) * 0.5f) && surface_midpoint(p, q, mid) &&
          lookup_direction(mid.position, mid.normal, eye_, box_, unit) && too_far(p.vertex, q.vertex, unit)))
      return kNoSplit;
    const uint64_t key = (uint64_t{std::min(p.vertex, q.vertex)} << 32) | std::max(p.vertex, q.vertex);
    if (auto it = s_.edges.find(key); it != s_.edges.end()) return it->second;
    if (used_ + added_ + 1 > vertex_limit_)
      return limit_error(limits_.max_vertices < kNoVertex ? "max_vertices" : "32-bit vertex indices", vertex_limit_,
                         "vertices", used_ + added_ + 1, t);
    const uint32_t result = static_cast<uint32_t>(s_.mesh.positions.size());
    s_.mesh.positions.push_back(mid.position);
    s_.mesh.normals.push_back(mid.normal);
    s_.units.push_back(unit);
    ++added_;
    s_.edges.emplace(key, result);
    return result;
  }

  // On a mesh edge (both ends with weight 0 on one corner), from that edge's two mesh vertices in index
  // order; inside the triangle, from its three corners.
  bool surface_midpoint(const SubCorner& p, const SubCorner& q, SurfacePoint& out) const {
    for (size_t k = 0; k < 3; ++k) {
      if (p.bary[k] != 0.0f || q.bary[k] != 0.0f) continue;
      size_t a = (k + 1) % 3, b = (k + 2) % 3;
      if (corners_[b] < corners_[a]) std::swap(a, b);
      return phong_edge_point(point(corners_[a]), point(corners_[b]), (p.bary[b] + q.bary[b]) * 0.5f, out);
    }
    return phong_triangle_point(point(corners_[0]), point(corners_[1]), point(corners_[2]), (p.bary + q.bary) * 0.5f,
                                out);
  }

  // Whether weights w are multiples of 2^-kMaxRefineLevel: the points refinement may make, at most
  // (2^L + 1)(2^L + 2) / 2 per mesh triangle, so that it ends however the error behaves (a kink in
  // the box-projected directions never converges). An edge's midpoint is on the grid or not from the
  // edge's own weights, which along a mesh edge are the same in both its triangles.
  static bool on_refinement_grid(const glm::vec3& w) {
    for (int k = 0; k < 3; ++k) {
      const float scaled = std::ldexp(w[k], kMaxRefineLevel);
      if (scaled != std::floor(scaled)) return false;
    }
    return true;
  }

  SurfacePoint point(uint32_t v) const { return {s_.mesh.positions[v], s_.mesh.normals[v]}; }

  // Whether interpolation between the ends' directions misses the true one at the midpoint by more
  // than the bound (ends in opposite directions: always).
  bool too_far(uint32_t p, uint32_t q, const glm::vec3& truth) const {
    glm::vec3 interpolated;
    if (!safe_normalize(s_.units[p] + s_.units[q], interpolated)) return true;
    const float angle = std::atan2(glm::length(glm::cross(interpolated, truth)), glm::dot(interpolated, truth));
    return angle > bound_;
  }

  Status emit(const SubTriangle3& c, size_t t) {
    if (s_.mesh.indices.size() + 3 > index_limit_)
      return limit_error(limits_.max_indices <= UINT32_MAX ? "max_indices" : "32-bit index ranges", index_limit_,
                         "indices", s_.mesh.indices.size() + 3, t);
    for (const SubCorner& k : c) s_.mesh.indices.push_back(k.vertex);
    return ok_status();
  }

  // The generator's split patterns (uv_split_pattern.h).
  void split(const SubTriangle3& c, const std::array<uint32_t, 3>& m) {
    SubTriangle3 mid;
    std::array<bool, 3> split{};
    for (size_t e = 0; e < 3; ++e) {
      mid[e] = SubCorner{m[e], (c[e].bary + c[(e + 1) % 3].bary) * 0.5f};
      split[e] = m[e] != kNoSplit;
    }
    split_triangle(c, mid, split, [&](const SubCorner& x, const SubCorner& y, const SubCorner& z) {
      stack_.push_back({x, y, z});
    });
  }

  glm::vec3 eye_;
  const BoxProjection* box_;
  const UvLimits& limits_;
  RefineScratch& s_;
  float bound_;  // radians
  size_t vertex_limit_, index_limit_;
  size_t used_ = 0, added_ = 0;
  size_t work_ = 0;
  std::array<uint32_t, 3> corners_{};
  std::vector<SubTriangle3> stack_;
};

}  // namespace

size_t RefineScratch::bytes() const {
  return mesh.positions.capacity() * sizeof(glm::vec3) + mesh.normals.capacity() * sizeof(glm::vec3) +
         mesh.indices.capacity() * sizeof(uint32_t) + units.capacity() * sizeof(glm::vec3) +
         edges.size() * (sizeof(uint64_t) + sizeof(uint32_t) + 2 * sizeof(void*));
}

float refine_bound_radians(const UvOptions& options) {
  return static_cast<float>(static_cast<double>(options.max_direction_error) * texel_angle(options.layout.face_size));
}

Result<RefineOutcome> refine_mesh(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                                  const UvOptions& options, const UvLimits& limits, RefineScratch& s,
                                  const MeshClusters* clusters) {
  const size_t nv = mesh.positions.size(), nt = mesh.triangle_count();
  s.mesh.positions.resize(nv);
  s.mesh.normals.resize(nv);
  s.mesh.indices.clear();
  s.units.resize(nv);
  s.edges.clear();
  s.outside_view = s.culled = s.proven = 0;
  const bool moved = !transform.is_identity();
  for (size_t v = 0; v < nv; ++v) {
    s.mesh.positions[v] = moved ? glm::vec3(transform.model() * glm::vec4(mesh.positions[v], 1.0f)) : mesh.positions[v];
    if (!finite(s.mesh.positions[v])) return RefineOutcome::GaveUp;
  }
  // The generator's culling, on the mesh triangles; the vertices of kept ones must have a direction.
  const ViewPyramid* view = options.view_culling ? &*options.view_culling : nullptr;
  std::vector<uint8_t> used(nv, 0);
  std::vector<uint32_t> kept;
  for (size_t t = 0; t < nt; ++t) {
    const std::array<uint32_t, 3> i = {mesh.indices[3 * t], mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]};
    if (i[0] >= nv || i[1] >= nv || i[2] >= nv) return RefineOutcome::GaveUp;
    const glm::vec3 &p0 = s.mesh.positions[i[0]], &p1 = s.mesh.positions[i[1]], &p2 = s.mesh.positions[i[2]];
    if (view && (outside_planes(*view, p0) & outside_planes(*view, p1) & outside_planes(*view, p2)) != 0) {
      ++s.outside_view;
      continue;
    }
    if (options.cull_backfaces && !(glm::dot(glm::cross(p1 - p0, p2 - p0), eye - p0) > 0.0f)) {
      ++s.culled;
      continue;
    }
    kept.push_back(static_cast<uint32_t>(t));
    for (uint32_t k : i) used[k] = 1;
  }
  size_t used_count = 0;
  const BoxProjection* box = options.box_projection ? &*options.box_projection : nullptr;
  for (size_t v = 0; v < nv; ++v) {
    const glm::vec3 n = mesh.normals[v];
    s.mesh.normals[v] = n;
    if (!used[v]) continue;
    ++used_count;
    if (!finite(n) || !safe_normalize(moved ? transform.normal_matrix() * n : n, s.mesh.normals[v]) ||
        !lookup_direction(s.mesh.positions[v], s.mesh.normals[v], eye, box, s.units[v]))
      return RefineOutcome::GaveUp;
  }
  Refiner refiner(options, eye, limits, s);
  refiner.set_base(used_count);
  const std::vector<MeshCluster>* cluster_list = clusters ? &clusters->clusters() : nullptr;
  size_t cluster = 0;  // the cluster of kept triangle t (both ascend)
  for (uint32_t t : kept) {
    const std::array<uint32_t, 3> i = {mesh.indices[3 * t], mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]};
    if (i[0] == i[1] || i[1] == i[2] || i[2] == i[0]) {  // no edge of its own to refine
      s.mesh.indices.insert(s.mesh.indices.end(), i.begin(), i.end());
      continue;
    }
    bool within = false;
    if (cluster_list) {
      while (t >= (*cluster_list)[cluster].first_triangle + (*cluster_list)[cluster].triangle_count) ++cluster;
      within = s.cluster_within[cluster] != 0;
    }
    if (within) ++s.proven;
    if (Status st = within ? refiner.whole(t, i) : refiner.triangle(t, i); !st) return st.error();
  }
  return RefineOutcome::Refined;
}

}  // namespace envmap::uv_detail
