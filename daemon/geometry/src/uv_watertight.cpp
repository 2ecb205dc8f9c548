#include "geometry/uv_watertight.h"

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <unordered_map>

namespace envmap {
namespace {

// A point of the surface, whatever face samples it: its position and normal bits (uv_watertight.h).
using PointBits = std::array<uint32_t, 6>;

PointBits bits_of(const UvVertex& v) {
  return {std::bit_cast<uint32_t>(v.position.x), std::bit_cast<uint32_t>(v.position.y),
          std::bit_cast<uint32_t>(v.position.z), std::bit_cast<uint32_t>(v.normal.x),
          std::bit_cast<uint32_t>(v.normal.y),   std::bit_cast<uint32_t>(v.normal.z)};
}

// A segment with its ends in a canonical order (lexicographic on the bits), so both triangles
// beside it build the same key whatever their winding.
struct SegmentKey {
  PointBits lo, hi;
  friend bool operator==(const SegmentKey&, const SegmentKey&) = default;
};

struct SegmentKeyHash {
  size_t operator()(const SegmentKey& k) const {
    uint64_t h = 1469598103934665603ull;
    for (const PointBits* p : {&k.lo, &k.hi})
      for (uint32_t x : *p) h = (h ^ x) * 1099511628211ull;
    return static_cast<size_t>(h);
  }
};

// The first use of a segment: how it ran and what its ends carried.
struct SegmentUse {
  uint32_t uses = 0;
  bool forward = false;  // first use ran lo -> hi
  uint32_t lo_vertex = 0, hi_vertex = 0;
};

bool same_bits(const glm::vec3& a, const glm::vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Whether two output vertices of the same point (position and normal, the key) agree where they
// must: on one face, in the atlas UVs and q too; across faces the UVs differ by design.
bool attributes_agree(const UvVertex& a, const UvVertex& b) {
  if (a.face != b.face) return true;
  return std::memcmp(&a.uv, &b.uv, sizeof a.uv) == 0 && same_bits(a.uvq, b.uvq);
}

}  // namespace

std::string WatertightReport::summary() const {
  return "segments " + std::to_string(segments) + ", open " + std::to_string(open_segments) + ", overused " +
         std::to_string(overused_segments) + ", same direction " + std::to_string(same_direction) +
         ", attribute mismatches " + std::to_string(attribute_mismatches) + ", degenerate triangles " +
         std::to_string(degenerate_triangles);
}

WatertightReport check_watertight(const UvBuffer& buffer) {
  WatertightReport report;
  std::unordered_map<SegmentKey, SegmentUse, SegmentKeyHash> segments;
  segments.reserve(buffer.indices.size());
  for (size_t t = 0; t + 2 < buffer.indices.size(); t += 3) {
    const std::array<uint32_t, 3> v = {buffer.indices[t], buffer.indices[t + 1], buffer.indices[t + 2]};
    std::array<PointBits, 3> p;
    for (size_t k = 0; k < 3; ++k) p[k] = bits_of(buffer.vertices[v[k]]);
    if (p[0] == p[1] || p[1] == p[2] || p[2] == p[0]) {
      ++report.degenerate_triangles;
      continue;
    }
    for (size_t k = 0; k < 3; ++k) {
      const size_t a = k, b = (k + 1) % 3;
      const bool forward = p[a] < p[b];
      const SegmentKey key = forward ? SegmentKey{p[a], p[b]} : SegmentKey{p[b], p[a]};
      const uint32_t lo_vertex = forward ? v[a] : v[b], hi_vertex = forward ? v[b] : v[a];
      SegmentUse& use = segments[key];
      if (++use.uses == 1) {
        use.forward = forward;
        use.lo_vertex = lo_vertex;
        use.hi_vertex = hi_vertex;
        continue;
      }
      if (use.uses != 2) continue;
      if (use.forward == forward) ++report.same_direction;
      if (!attributes_agree(buffer.vertices[use.lo_vertex], buffer.vertices[lo_vertex]) ||
          !attributes_agree(buffer.vertices[use.hi_vertex], buffer.vertices[hi_vertex]))
        ++report.attribute_mismatches;
    }
  }
  report.segments = segments.size();
  for (const auto& [key, use] : segments) {
    if (use.uses == 1) ++report.open_segments;
    if (use.uses > 2) ++report.overused_segments;
  }
  return report;
}

}  // namespace envmap
