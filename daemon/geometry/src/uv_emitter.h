// Internal to the UV generator: the per-triangle work of its last pass (subdivision of wide
// triangles, the one-face fast path, cube clipping) and the vertex format it writes. One
// TriangleEmitter runs per task; each writes only its own ChunkOutput, which the generator merges in
// task order, so the buffer does not depend on how many threads made it. Every vertex and index it
// adds is first counted against the call's limits (uv_budget.h), and it polls for a stop between
// triangles and between sub-triangles: a task that must stop leaves its output incomplete and says so.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/cube_clip.h"
#include "geometry/cube_face.h"
#include "geometry/uv_buffer.h"
#include "geometry/uv_generator.h"
#include "uv_budget.h"

namespace envmap::uv_detail {

inline constexpr uint32_t kNoVertex = std::numeric_limits<uint32_t>::max();
inline constexpr size_t kNoElement = std::numeric_limits<size_t>::max();  // no failing vertex or triangle

// A corner of a (sub)triangle as the emitter sees it.
struct Corner {
  glm::vec3 position;  // world
  glm::vec3 normal;    // world, unit
  glm::vec3 unit;      // the lookup direction (reflection, or its box projection), unit length:
                       // the clipper is best conditioned on unit directions
  CubeFace face;       // face of `unit` by the tie rule
  uint32_t vertex;     // the shared output vertex on `face`, kNoVertex for subdivision points
};

struct SubTriangle {
  std::array<Corner, 3> c;
  int depth;
};

// What the triangle pass needs of a used mesh vertex, in one 20-byte record: the fast path reads three.
struct VertexLookup {
  glm::vec3 unit;   // the lookup direction
  uint32_t output;  // its output vertex
  CubeFace face;    // the face of `unit`
};
static_assert(sizeof(VertexLookup) == 20, "estimate_uv_buffer counts 20 bytes per mesh vertex");

// atlas_uv as one multiply-add per face: every output vertex needs one.
class AtlasUvMap {
 public:
  explicit AtlasUvMap(const AtlasLayout& layout);
  [[gnu::always_inline]] UvVertex vertex(CubeFace f, const glm::vec3& position, const glm::vec3& normal, glm::vec2 st,
                                         float q) const {
    UvVertex v;
    v.position = position;
    v.normal = normal;
    const FaceUv& map = face_uv_[static_cast<size_t>(face_index(f))];
    v.uv = map.origin + st * map.extent;
    v.uvq = glm::vec3(v.uv * q, q);
    v.face = static_cast<uint32_t>(face_index(f));
    return v;
  }
  [[gnu::always_inline]] UvVertex vertex(CubeFace f, const glm::vec3& position, const glm::vec3& normal,
                                         const glm::vec3& direction) const {
    return vertex(f, position, normal, face_st(f, direction), face_major(f, direction));
  }
  // The same vertex, written in place field by field: the per-vertex pass's form. A UvVertex built
  // on the stack and then copied is stored in pieces and loaded whole, which stalls store
  // forwarding on every vertex (measured: a third of that pass).
  [[gnu::always_inline]] void write(UvVertex& v, CubeFace f, const glm::vec3& position, const glm::vec3& normal,
                                    glm::vec2 st, float q) const {
    const FaceUv& map = face_uv_[static_cast<size_t>(face_index(f))];
    const glm::vec2 uv = map.origin + st * map.extent;
    v.position = position;
    v.normal = normal;
    v.uv = uv;
    v.uvq = glm::vec3(uv * q, q);
    v.face = static_cast<uint32_t>(face_index(f));
  }

 private:
  struct FaceUv {
    glm::vec2 origin, extent;  // atlas uv of (s, t) = (0, 0), and of (1, 1) minus it
  };
  std::array<FaceUv, 6> face_uv_;
};

// What one task of the triangle pass produces.
struct ChunkOutput {
  // Triangles of the task's range that survived culling: the first kept_count of `kept`, which only
  // grows (resizing it down and up again each frame would zero it each time).
  std::vector<uint32_t> kept;
  size_t kept_count = 0;
  std::array<std::vector<uint32_t>, 6> face_indices;
  // Vertices made by clipping and subdivision. Indices refer to them as base + k, where base is the
  // number of shared mesh vertices; the merge moves them behind the previous tasks' extras.
  std::vector<UvVertex> extra;
  UvStats stats;  // the counts this task made (culled, single_face, clipped, ...)
  uint64_t clusters_skipped = 0;
  std::vector<SubTriangle> stack;  // subdivision work list, capacity reused
  ClipResult<float> clip;
  size_t first_bad_triangle = kNoElement;  // index check failure in this task's range, if any
  // A limit this task found exceeded, the total it reached and the mesh triangle that crossed it.
  enum class Over : uint8_t { None, Vertices, Indices };
  Over over = Over::None;
  size_t over_reached = 0;
  size_t over_triangle = kNoElement;
  // Where the merge puts this task's output: its first extra vertex, and each face's first index.
  size_t extra_at = 0;
  std::array<size_t, 6> index_at{};

  void reset() {
    kept_count = 0;
    for (std::vector<uint32_t>& list : face_indices) list.clear();
    extra.clear();
    stats = {};
    clusters_skipped = 0;
    first_bad_triangle = kNoElement;
    over = Over::None;
    over_reached = 0;
    over_triangle = kNoElement;
  }
};

// What the triangle pass's tasks share besides the options: the limits of the buffer and the stop flag.
struct PassLimits {
  SharedCount& vertices;  // every output vertex: the shared ones, then each task's extras
  SharedCount& indices;
  StopFlag& stop;
};

class TriangleEmitter {
 public:
  // `base` output vertices are the shared ones (base <= limits.vertices.limit).
  TriangleEmitter(const UvOptions& options, glm::vec3 eye, const AtlasUvMap& uv_map, uint32_t base, ChunkOutput& out,
                  PassLimits& limits);

  // The corner at x with unit normal n; false when its reflection is undefined (eye on x).
  bool make_corner(const glm::vec3& x, const glm::vec3& n, Corner& c) const;
  // The whole treatment of one mesh triangle: subdivision, fast path or clipping.
  void triangle(const Corner& a, const Corner& b, const Corner& c);
  // Whether no edge between these lookup directions is wider than max_edge_angle_deg: with one face
  // for all three, the condition of the one-face fast path.
  bool edges_within_limit(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) const {
    return !wide(a, b) && !wide(b, c) && !wide(c, a);
  }

  void add_triangle(CubeFace f, uint32_t a, uint32_t b, uint32_t c) {
    if (!indices_.take(3)) return over(ChunkOutput::Over::Indices, indices_.reached());
    std::vector<uint32_t>& list = out_.face_indices[static_cast<size_t>(face_index(f))];
    if (list.size() + 3 > list.capacity()) reserve_within(list, list.size() + 3, index_cap_);
    list.push_back(a);
    list.push_back(b);
    list.push_back(c);
  }

  // Counts `units` of work (a fast-path triangle is 1) and polls the stop flag every kPollWork;
  // true once this task must stop: a cancel, another task's failure, or a limit it crossed itself.
  bool tick(uint32_t units) {
    work_ += units;
    if (work_ >= kPollWork) {
      work_ = 0;
      if (limits_.stop.poll()) halted_ = true;
    }
    return halted_;
  }

 private:
  bool wide(const glm::vec3& a, const glm::vec3& b) const { return glm::dot(a, b) < cos_max_; }
  bool wide(const Corner& a, const Corner& b) const { return wide(a.unit, b.unit); }
  bool edges_within_limit(const Corner& a, const Corner& b, const Corner& c) const {
    return edges_within_limit(a.unit, b.unit, c.unit);
  }
  bool midpoint(const Corner& a, const Corner& b, Corner& m) const;
  void subdivide_or_leaf(const SubTriangle& t);
  uint32_t add_vertex(const UvVertex& v);
  uint32_t vertex_on(const Corner& c, CubeFace f);
  void leaf(const Corner& a, const Corner& b, const Corner& c);
  void wide_leaf(const Corner& a, const Corner& b, const Corner& c);
  void snapped_leaf(const Corner& a, const Corner& b, const Corner& c);  // uv_snapped_leaf.cpp
  // Whether an edge between these corners may belong to a clipped (not snapped) leaf, whose clip
  // points on it a snapped leaf must then repeat: its ends within 90 degrees (wide_leaf's test) or
  // within max_edge_angle_deg (leaf's). Symmetric in (a, b).
  bool edge_clip_points_shared(const Corner& a, const Corner& b) const {
    return glm::dot(a.unit, b.unit) >= std::min(cos_max_, 0.0f);
  }
  // The output vertex of a clip point that is not a corner; its normal from the point's data alone.
  uint32_t clip_vertex(CubeFace f, const ClipPoint<float>& p, const std::array<const Corner*, 3>& k);
  void over(ChunkOutput::Over what, size_t reached);  // a limit crossed: record it, stop every task

  const UvOptions& opt_;
  const BoxProjection* box_;
  glm::vec3 eye_;
  const AtlasUvMap& uv_map_;
  uint32_t base_;
  ChunkOutput& out_;
  float cos_max_;
  PassLimits& limits_;
  TaskCount vertices_, indices_;
  size_t extra_cap_;  // the most extra vertices the limit lets one task hold
  size_t index_cap_;  // the most indices one face list may hold
  uint32_t work_ = 0;
  bool halted_ = false;
};

}  // namespace envmap::uv_detail
