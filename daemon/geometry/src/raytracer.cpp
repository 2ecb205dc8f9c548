#include "geometry/raytracer.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec4.hpp>

#include "geometry/vector_util.h"

namespace envmap {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Pixels a render thread shades between cancel polls: at most a few hundred microseconds of work even
// for a mesh traced with every bounce.
constexpr int kPixelsPerPoll = 256;

// r = d - 2(d.n)n, renormalised so that rounding does not accumulate over bounces.
glm::vec3 reflect_ray(glm::vec3 d, glm::vec3 n) { return glm::normalize(d - 2.0f * glm::dot(d, n) * n); }

// ----------------------------------------------------------------------------------------- sphere

// The nearer hit beyond t_min of a unit-direction ray, or a negative number. The discriminant is
// r^2 - |oc - b d|^2 (the squared distance of the centre from the ray), not b^2 - (|oc|^2 - r^2): the
// latter cancels catastrophically far from the sphere and turns grazing hits into noise.
float hit_sphere(const MirrorSphere& sphere, glm::vec3 o, glm::vec3 d, float t_min) {
  const glm::vec3 oc = o - sphere.centre;
  const float b = glm::dot(oc, d);
  const glm::vec3 closest = oc - b * d;
  const float h2 = sphere.radius * sphere.radius - glm::dot(closest, closest);
  if (h2 < 0.0f) return -1.0f;
  const float h = std::sqrt(h2);
  const float t_near = -b - h, t_far = -b + h;
  if (t_near > t_min) return t_near;
  if (t_far > t_min) return t_far;
  return -1.0f;
}

}  // namespace

// -------------------------------------------------------------------------------------------- BVH

// The mirror mesh in world space, triangles ordered by the leaves of a binned-SAH bounding volume
// hierarchy. Nodes are 32 bytes; an interior node's left child follows it, the right one is at
// `offset`; a leaf holds triangles [offset, offset + count).
struct RayTracer::MeshBvh {
  struct Node {
    glm::vec3 lo;
    uint32_t offset;
    glm::vec3 hi;
    uint32_t count;  // 0 for an interior node
  };
  static_assert(sizeof(Node) == 32, "two nodes per cache line");
  struct Triangle {
    glm::vec3 v0, e1, e2;  // v1 = v0 + e1, v2 = v0 + e2: what Moller-Trumbore needs
  };
  struct Normals {
    glm::vec3 n0, n1, n2;  // world space, unit
  };

  std::vector<Node> nodes;
  std::vector<Triangle> triangles;
  std::vector<Normals> normals;
  glm::vec3 bounds_lo{kInf}, bounds_hi{-kInf};  // of every triangle

  static constexpr int kStackSize = 128;
  static constexpr int kMedianSplitDepth = 64;  // beyond this, halve by count: depth stays < kStackSize

  struct Hit {
    float t = kInf;
    uint32_t triangle = 0;
    float u = 0.0f, v = 0.0f;
  };

  static std::unique_ptr<MeshBvh> build(const MirrorMesh& mirror);
  bool intersect(glm::vec3 o, glm::vec3 d, float t_min, Hit& hit) const;
  glm::vec3 shading_normal(const Hit& hit, glm::vec3 d) const;

 private:
  struct Prim {
    glm::vec3 lo, hi, centroid;
    uint32_t source;
  };
  void build_node(std::vector<Prim>& prims, uint32_t begin, uint32_t end, int depth);
};

namespace {

float surface_area(glm::vec3 lo, glm::vec3 hi) {
  const glm::vec3 e = glm::max(hi - lo, glm::vec3(0.0f));
  return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
}

}  // namespace

std::unique_ptr<RayTracer::MeshBvh> RayTracer::MeshBvh::build(const MirrorMesh& mirror) {
  auto bvh = std::make_unique<MeshBvh>();
  const Mesh& mesh = mirror.mesh;
  const glm::mat4& model = mirror.transform.model();
  const glm::mat3& normal_matrix = mirror.transform.normal_matrix();

  std::vector<glm::vec3> world_pos(mesh.positions.size()), world_nrm(mesh.normals.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    world_pos[i] = glm::vec3(model * glm::vec4(mesh.positions[i], 1.0f));
    world_nrm[i] = glm::normalize(normal_matrix * mesh.normals[i]);
  }

  std::vector<Prim> prims;
  prims.reserve(mesh.triangle_count());
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const glm::vec3 a = world_pos[mesh.indices[3 * t]], b = world_pos[mesh.indices[3 * t + 1]],
                    c = world_pos[mesh.indices[3 * t + 2]];
    // A zero-area triangle can never be hit by Moller-Trumbore (det = 0); leaving it out keeps it out
    // of the boxes too.
    if (glm::dot(glm::cross(b - a, c - a), glm::cross(b - a, c - a)) <= 0.0f) continue;
    const glm::vec3 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
    prims.push_back({lo, hi, (lo + hi) * 0.5f, static_cast<uint32_t>(t)});
    bvh->bounds_lo = glm::min(bvh->bounds_lo, lo);
    bvh->bounds_hi = glm::max(bvh->bounds_hi, hi);
  }

  if (!prims.empty()) {
    bvh->nodes.reserve(2 * prims.size());
    bvh->build_node(prims, 0, static_cast<uint32_t>(prims.size()), 0);
  }
  // Triangles in leaf order, so a leaf's triangles are contiguous in memory.
  bvh->triangles.reserve(prims.size());
  bvh->normals.reserve(prims.size());
  for (const Prim& p : prims) {
    const uint32_t* idx = &mesh.indices[3 * static_cast<size_t>(p.source)];
    const uint32_t i0 = idx[0], i1 = idx[1], i2 = idx[2];
    bvh->triangles.push_back({world_pos[i0], world_pos[i1] - world_pos[i0], world_pos[i2] - world_pos[i0]});
    bvh->normals.push_back({world_nrm[i0], world_nrm[i1], world_nrm[i2]});
  }
  return bvh;
}

void RayTracer::MeshBvh::build_node(std::vector<Prim>& prims, uint32_t begin, uint32_t end, int depth) {
  const uint32_t index = static_cast<uint32_t>(nodes.size());
  nodes.push_back({});
  glm::vec3 lo(kInf), hi(-kInf), clo(kInf), chi(-kInf);
  for (uint32_t i = begin; i < end; ++i) {
    lo = glm::min(lo, prims[i].lo);
    hi = glm::max(hi, prims[i].hi);
    clo = glm::min(clo, prims[i].centroid);
    chi = glm::max(chi, prims[i].centroid);
  }
  nodes[index].lo = lo;
  nodes[index].hi = hi;
  const uint32_t count = end - begin;

  auto make_leaf = [&] {
    nodes[index].offset = begin;
    nodes[index].count = count;
  };
  constexpr uint32_t kMinLeaf = 2, kMaxLeaf = 8;
  if (count <= kMinLeaf) return make_leaf();

  const glm::vec3 extent = chi - clo;
  const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
  if (!(extent[axis] > 0.0f)) return make_leaf();  // all centroids coincide: no split separates them

  uint32_t mid = begin;
  if (depth < kMedianSplitDepth) {
    // Binned surface-area heuristic along the widest centroid axis.
    constexpr int kBins = 16;
    struct Bin {
      glm::vec3 lo{kInf}, hi{-kInf};
      uint32_t count = 0;
    };
    std::array<Bin, kBins> bins{};
    const float scale = static_cast<float>(kBins) / extent[axis];
    auto bin_of = [&](const Prim& p) {
      return std::min(kBins - 1, static_cast<int>((p.centroid[axis] - clo[axis]) * scale));
    };
    for (uint32_t i = begin; i < end; ++i) {
      Bin& b = bins[static_cast<size_t>(bin_of(prims[i]))];
      b.lo = glm::min(b.lo, prims[i].lo);
      b.hi = glm::max(b.hi, prims[i].hi);
      ++b.count;
    }
    // Sweep from the right to get every suffix's box, then from the left evaluating each split.
    std::array<float, kBins> right_area{};
    std::array<uint32_t, kBins> right_count{};
    glm::vec3 rlo(kInf), rhi(-kInf);
    uint32_t rc = 0;
    for (int b = kBins - 1; b > 0; --b) {
      rlo = glm::min(rlo, bins[static_cast<size_t>(b)].lo);
      rhi = glm::max(rhi, bins[static_cast<size_t>(b)].hi);
      rc += bins[static_cast<size_t>(b)].count;
      right_area[static_cast<size_t>(b)] = surface_area(rlo, rhi);
      right_count[static_cast<size_t>(b)] = rc;
    }
    glm::vec3 llo(kInf), lhi(-kInf);
    uint32_t lc = 0;
    float best_cost = kInf;
    int best_split = -1;
    for (int b = 1; b < kBins; ++b) {  // split between bin b-1 and bin b
      llo = glm::min(llo, bins[static_cast<size_t>(b - 1)].lo);
      lhi = glm::max(lhi, bins[static_cast<size_t>(b - 1)].hi);
      lc += bins[static_cast<size_t>(b - 1)].count;
      if (lc == 0 || right_count[static_cast<size_t>(b)] == 0) continue;
      const float cost = surface_area(llo, lhi) * static_cast<float>(lc) +
                         right_area[static_cast<size_t>(b)] * static_cast<float>(right_count[static_cast<size_t>(b)]);
      if (cost < best_cost) {
        best_cost = cost;
        best_split = b;
      }
    }
    // Costs relative to the parent's area; one traversal step costs about one triangle test.
    const float leaf_cost = static_cast<float>(count);
    const float split_cost = 1.0f + best_cost / std::fmax(surface_area(lo, hi), std::numeric_limits<float>::min());
    if (count <= kMaxLeaf && split_cost >= leaf_cost) return make_leaf();
    if (best_split >= 0) {
      auto it = std::partition(prims.begin() + begin, prims.begin() + end,
                               [&](const Prim& p) { return bin_of(p) < best_split; });
      mid = static_cast<uint32_t>(it - prims.begin());
    }
  }
  if (mid == begin || mid == end) {
    // Deep, or the bins did not separate anything: halve by count, which bounds the depth.
    mid = begin + count / 2;
    std::nth_element(prims.begin() + begin, prims.begin() + mid, prims.begin() + end,
                     [&](const Prim& a, const Prim& b) { return a.centroid[axis] < b.centroid[axis]; });
  }
  build_node(prims, begin, mid, depth + 1);
  nodes[index].offset = static_cast<uint32_t>(nodes.size());
  nodes[index].count = 0;
  build_node(prims, mid, end, depth + 1);
}

bool RayTracer::MeshBvh::intersect(glm::vec3 o, glm::vec3 d, float t_min, Hit& hit) const {
  if (nodes.empty()) return false;
  // 1/0 would give inf and then 0 * inf = NaN for an origin on a slab plane; a tiny component instead
  // gives a huge but finite slope, which orders the slabs the same way.
  glm::vec3 inv;
  for (int i = 0; i < 3; ++i) {
    const float c = std::fabs(d[i]) < 1e-20f ? std::copysign(1e-20f, d[i]) : d[i];
    inv[i] = 1.0f / c;
  }
  // Rounding can put a hit on a box face a hair outside the slab interval; widen the exit a little
  // (PBRT's 1 + 2*gamma(3)) so that triangles on box faces are never lost.
  constexpr float kExitWiden = 1.0f + 2.0f * 3.0f * std::numeric_limits<float>::epsilon();
  auto box_entry = [&](const Node& n, float t_best) {
    const glm::vec3 t0 = (n.lo - o) * inv, t1 = (n.hi - o) * inv;
    const glm::vec3 tn = glm::min(t0, t1), tf = glm::max(t0, t1);
    const float enter = std::max(std::max(tn.x, tn.y), std::max(tn.z, t_min));
    const float exit = std::min(std::min(tf.x, tf.y), std::min(tf.z, t_best)) * kExitWiden;
    return enter <= exit ? enter : kInf;
  };

  // Barycentric slack: a ray through a shared edge must not slip between the two triangles.
  constexpr float kEdgeSlack = 1e-6f;
  bool found = false;
  std::array<uint32_t, kStackSize> stack;
  int top = 0;
  uint32_t node = 0;
  if (box_entry(nodes[0], hit.t) == kInf) return false;
  for (;;) {
    const Node& n = nodes[node];
    if (n.count > 0) {
      for (uint32_t i = n.offset; i < n.offset + n.count; ++i) {
        const Triangle& tri = triangles[i];
        const glm::vec3 p = glm::cross(d, tri.e2);
        const float det = glm::dot(tri.e1, p);
        if (std::fabs(det) < 1e-30f) continue;  // ray in the triangle's plane
        const float inv_det = 1.0f / det;
        const glm::vec3 s = o - tri.v0;
        const float u = glm::dot(s, p) * inv_det;
        if (u < -kEdgeSlack || u > 1.0f + kEdgeSlack) continue;
        const glm::vec3 q = glm::cross(s, tri.e1);
        const float v = glm::dot(d, q) * inv_det;
        if (v < -kEdgeSlack || u + v > 1.0f + kEdgeSlack) continue;
        const float t = glm::dot(tri.e2, q) * inv_det;
        if (t > t_min && t < hit.t) {
          hit = {t, i, u, v};
          found = true;
        }
      }
    } else {
      // Visit the nearer child first; the other waits on the stack unless the hit so far beats it.
      uint32_t near_child = node + 1, far_child = n.offset;
      float near_t = box_entry(nodes[near_child], hit.t), far_t = box_entry(nodes[far_child], hit.t);
      if (far_t < near_t) {
        std::swap(near_child, far_child);
        std::swap(near_t, far_t);
      }
      if (near_t != kInf) {
        if (far_t != kInf) {
          assert(top < kStackSize);
          stack[static_cast<size_t>(top++)] = far_child;
        }
        node = near_child;
        continue;
      }
    }
    // Pop the next subtree that can still hold a nearer hit.
    for (;;) {
      if (top == 0) return found;
      node = stack[static_cast<size_t>(--top)];
      if (box_entry(nodes[node], hit.t) != kInf) break;
    }
  }
}

glm::vec3 RayTracer::MeshBvh::shading_normal(const Hit& hit, glm::vec3 d) const {
  // The slack above allows barycentrics a hair outside the triangle; clamp before interpolating.
  const float u = std::clamp(hit.u, 0.0f, 1.0f), v = std::clamp(hit.v, 0.0f, 1.0f - u);
  const Normals& n = normals[hit.triangle];
  const glm::vec3 interpolated = (1.0f - u - v) * n.n0 + u * n.n1 + v * n.n2;
  const float len2 = glm::dot(interpolated, interpolated);
  if (len2 > 1e-12f) return interpolated / std::sqrt(len2);
  // Vertex normals that cancel out: the geometric normal, facing the ray, is the only sound choice.
  const Triangle& tri = triangles[hit.triangle];
  const glm::vec3 g = glm::normalize(glm::cross(tri.e1, tri.e2));
  return glm::dot(g, d) > 0.0f ? -g : g;
}

// -------------------------------------------------------------------------------------- RayTracer

RayTracer::RayTracer(const Scene& scene, std::unique_ptr<MeshBvh> bvh) : scene_(&scene), bvh_(std::move(bvh)) {
  // Secondary rays start this far past the surface they leave, so they do not hit it again through
  // rounding: a millionth-scale fraction of the object's size.
  float size;
  if (bvh_)
    size = glm::length(bvh_->bounds_hi - bvh_->bounds_lo);
  else
    size = 2.0f * std::get<MirrorSphere>(scene.mirror).radius;
  offset_ = 1e-5f * size;
}

RayTracer::RayTracer(RayTracer&&) noexcept = default;
RayTracer& RayTracer::operator=(RayTracer&&) noexcept = default;
RayTracer::~RayTracer() = default;

Result<RayTracer> RayTracer::create(const Scene& scene) {
  if (Status s = validate_scene(scene); !s) return s.error();
  std::unique_ptr<MeshBvh> bvh;
  if (const auto* mirror = std::get_if<MirrorMesh>(&scene.mirror)) {
    bvh = MeshBvh::build(*mirror);
    if (bvh->triangles.empty()) return Error{"mirror mesh: every triangle has zero area"};
  }
  return RayTracer(scene, std::move(bvh));
}

std::optional<SurfaceSample> RayTracer::intersect_mirror(glm::vec3 origin, glm::vec3 dir, float t_min) const {
  assert(finite(origin) && finite(dir) && glm::dot(dir, dir) > 0.0f);
  const glm::vec3 d = glm::normalize(dir);
  SurfaceSample sample;
  sample.incident = d;
  if (bvh_) {
    MeshBvh::Hit hit;
    if (!bvh_->intersect(origin, d, t_min, hit)) return std::nullopt;
    sample.distance = hit.t;
    sample.point = origin + hit.t * d;
    sample.normal = bvh_->shading_normal(hit, d);
  } else {
    const MirrorSphere& sphere = std::get<MirrorSphere>(scene_->mirror);
    const float t = hit_sphere(sphere, origin, d, t_min);
    if (!(t > t_min)) return std::nullopt;
    sample.distance = t;
    sample.point = origin + t * d;
    sample.normal = glm::normalize(sample.point - sphere.centre);
  }
  sample.reflection = reflect_ray(d, sample.normal);
  return sample;
}

std::optional<SurfaceSample> RayTracer::sample_pixel(const Camera& camera, int x, int y) const {
  const Ray ray = camera.ray(x, y);
  return intersect_mirror(ray.origin, ray.direction);
}

glm::vec4 RayTracer::shade_pixel(const Camera& camera, int x, int y, const TraceOptions& options,
                                 bool* on_mirror) const {
  return shade_ray(camera.ray(x, y), options, on_mirror);
}

glm::vec4 RayTracer::shade_ray(const Ray& ray, const TraceOptions& options, bool* on_mirror) const {
  std::optional<SurfaceSample> hit = intersect_mirror(ray.origin, ray.direction);
  if (on_mirror != nullptr) *on_mirror = hit.has_value();
  if (!hit) return trace_walls(*scene_, ray.origin, ray.direction);
  glm::vec3 origin = hit->point, dir = hit->reflection;
  if (options.self_reflection) {
    for (int bounce = 1; bounce < options.max_bounces; ++bounce) {
      const std::optional<SurfaceSample> next = intersect_mirror(origin, dir, offset_);
      if (!next) break;
      origin = next->point;
      dir = next->reflection;
    }
  }
  return trace_walls(*scene_, options.distant_environment ? scene_->room.capture_centre : origin, dir);
}

glm::vec4 RayTracer::shade_supersampled(const Camera& camera, int x, int y, int n, const TraceOptions& options,
                                        bool& on_mirror) const {
  // Sub-pixel centres (i + 0.5) / n. For an odd n = 2k + 1 the middle one is (k + 0.5) / (2k + 1), 0.5
  // exactly in float (both operands and the quotient are representable), so its ray is
  // camera.ray(x, y) to the bit and gives the mask; an even n has no sample there and shoots the
  // centre ray for the mask alone.
  glm::vec4 sum(0.0f);
  on_mirror = false;
  for (int j = 0; j < n; ++j) {
    const float py = static_cast<float>(y) + (static_cast<float>(j) + 0.5f) / static_cast<float>(n);
    for (int i = 0; i < n; ++i) {
      const float px = static_cast<float>(x) + (static_cast<float>(i) + 0.5f) / static_cast<float>(n);
      bool hit = false;
      sum += shade_ray(camera.ray_through(px, py), options, &hit);
      if (n % 2 == 1 && 2 * i + 1 == n && 2 * j + 1 == n) on_mirror = hit;
    }
  }
  if (n % 2 == 0) {
    const Ray centre = camera.ray(x, y);
    on_mirror = intersect_mirror(centre.origin, centre.direction).has_value();
  }
  return sum / static_cast<float>(n * n);
}

Result<ReferenceImage> RayTracer::render(const Pose& pose, const TraceOptions& options) const {
  Result<Camera> camera = Camera::from_pose(pose);
  if (!camera) return camera.error();
  if (!strictly_inside(scene_->room, pose.eye)) return Error{"pose: the eye is not inside the room"};
  if (const auto* sphere = std::get_if<MirrorSphere>(&scene_->mirror)) {
    const glm::vec3 to_eye = pose.eye - sphere->centre;
    if (glm::dot(to_eye, to_eye) <= sphere->radius * sphere->radius)
      return Error{"pose: the eye is inside the mirror sphere"};
  }
  if (options.max_bounces < 1) return Error{"trace options: max_bounces must be at least 1"};
  if (options.threads < 0) return Error{"trace options: threads must not be negative"};
  const int n = options.samples_per_axis;
  if (n < 1 || n > kMaxSamplesPerAxis)
    return Error{"trace options: samples_per_axis must be in [1, " + std::to_string(kMaxSamplesPerAxis) + "], got " +
                 std::to_string(n)};

  if (stop_requested(options.cancel)) return Error{"trace cancelled", ErrorKind::Cancelled};
  ReferenceImage out{Image(pose.width, pose.height), Mask(pose.width, pose.height)};
  std::atomic<int> next_row{0};
  // The first thread to see the token raises this; the others stop at their next poll.
  std::atomic<bool> stopped{false};
  auto stop = [&] {
    if (stopped.load(std::memory_order_relaxed)) return true;
    if (!stop_requested(options.cancel)) return false;
    stopped.store(true, std::memory_order_relaxed);
    return true;
  };
  // The same work between polls at every N.
  const int pixels_per_poll = std::max(1, kPixelsPerPoll / (n * n));
  auto work = [&] {
    for (int y = next_row.fetch_add(1); y < pose.height; y = next_row.fetch_add(1)) {
      for (int x0 = 0; x0 < pose.width; x0 += pixels_per_poll) {
        if (stop()) return;
        for (int x = x0, end = std::min(pose.width, x0 + pixels_per_poll); x < end; ++x) {
          bool on_mirror = false;
          const glm::vec4 c = n == 1 ? shade_pixel(camera.value(), x, y, options, &on_mirror)
                                     : shade_supersampled(camera.value(), x, y, n, options, on_mirror);
          put_pixel(out.image, x, y, glm::vec4(c.r, c.g, c.b, 255.0f));
          out.mask.at(x, y) = on_mirror ? 1 : 0;
        }
      }
    }
  };
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, std::min(pose.height, 64));
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads - 1));
  for (int i = 1; i < threads; ++i) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (stopped.load(std::memory_order_relaxed)) return Error{"trace cancelled", ErrorKind::Cancelled};
  return out;
}

uint64_t estimate_trace_work(const Scene& scene, const Pose& pose, const TraceOptions& options) {
  if (pose.width <= 0 || pose.height <= 0) return 0;
  const uint64_t pixels = static_cast<uint64_t>(pose.width) * static_cast<uint64_t>(pose.height);
  const uint64_t bounces = options.self_reflection ? static_cast<uint64_t>(std::max(options.max_bounces, 1)) : 1;
  const uint64_t n = static_cast<uint64_t>(std::clamp(options.samples_per_axis, 1, kMaxSamplesPerAxis));
  uint64_t per_ray = 1;
  if (const auto* mirror = std::get_if<MirrorMesh>(&scene.mirror))
    per_ray = static_cast<uint64_t>(std::bit_width(std::max<uint64_t>(mirror->mesh.triangle_count(), 1)));
  // Saturates rather than wraps for an absurd max_bounces: the caller compares it with a bound.
  uint64_t work = 0;
  if (__builtin_mul_overflow(pixels * n * n, 1 + bounces, &work) || __builtin_mul_overflow(work, per_ray, &work))
    return std::numeric_limits<uint64_t>::max();
  return work;
}

Result<ReferenceImage> trace_reference(const Scene& scene, const Pose& pose, const TraceOptions& options) {
  Result<RayTracer> tracer = RayTracer::create(scene);
  if (!tracer) return tracer.error();
  return tracer->render(pose, options);
}

}  // namespace envmap
