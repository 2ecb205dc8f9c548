// The watertightness check (geometry/uv_watertight.h) and the generator's buffers under it: the check
// must find a T-junction when there is one, and every adversarial case (watertight_cases.h) must
// come out watertight. Each case prints its counts, so a failure shows how many segments are open.
#include "geometry/uv_watertight.h"

#include <cstdio>
#include <random>

#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"
#include "watertight_cases.h"

namespace envmap {
namespace {

UvVertex at(glm::vec3 p, uint32_t face = 0) {
  UvVertex v{};
  v.position = p;
  v.normal = glm::vec3(0, 0, 1);
  v.uvq = glm::vec3(0, 0, 1);
  v.face = face;
  return v;
}

UvBuffer buffer_of(std::vector<UvVertex> vertices, std::vector<uint32_t> indices) {
  UvBuffer b;
  b.vertices = std::move(vertices);
  b.indices = std::move(indices);
  return b;
}

// A tetrahedron, wound consistently: closed, each of its six edges used once in each direction.
std::vector<UvVertex> tetrahedron_vertices() { return {at({0, 0, 0}), at({1, 0, 0}), at({0, 1, 0}), at({0, 0, 1})}; }
const std::vector<uint32_t> kTetrahedron = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};

TEST(UvWatertight, ClosedTetrahedronIsWatertight) {
  const WatertightReport r = check_watertight(buffer_of(tetrahedron_vertices(), kTetrahedron));
  EXPECT_TRUE(r.watertight()) << r.summary();
  EXPECT_EQ(r.segments, 6u);
}

TEST(UvWatertight, FindsATJunction) {
  // The tetrahedron with edge (0, 1) cut at its midpoint 4 in one of its two triangles only.
  std::vector<UvVertex> v = tetrahedron_vertices();
  v.push_back(at({0.5f, 0, 0}));
  const WatertightReport r = check_watertight(buffer_of(v, {0, 2, 1, 0, 4, 3, 4, 1, 3, 0, 3, 2, 1, 2, 3}));
  EXPECT_FALSE(r.watertight());
  EXPECT_EQ(r.open_segments, 3u) << r.summary();  // (0, 1) on one side, (0, 4) and (4, 1) on the other
}

TEST(UvWatertight, FindsFlippedWindingAndTornUvs) {
  std::vector<UvVertex> v = tetrahedron_vertices();
  std::vector<uint32_t> flipped = kTetrahedron;
  std::swap(flipped[10], flipped[11]);
  EXPECT_EQ(check_watertight(buffer_of(v, flipped)).same_direction, 3u);
  // Triangle (1, 2, 3) takes a copy of vertex 3 with other UVs on the same face: its two segments
  // at that corner tear.
  v.push_back(v[3]);
  v.back().uv = glm::vec2(0.5f);
  std::vector<uint32_t> torn = kTetrahedron;
  torn[11] = 4;
  WatertightReport r = check_watertight(buffer_of(v, torn));
  EXPECT_EQ(r.open_segments, 0u) << r.summary();
  EXPECT_EQ(r.attribute_mismatches, 2u) << r.summary();
  // On another face the UVs may differ (a face boundary), the normal may not: with another normal the
  // copy is another point, and the two segments at it are open on both sides.
  v.back().face = 1;
  EXPECT_TRUE(check_watertight(buffer_of(v, torn)).watertight());
  v.back().normal = glm::vec3(0, 1, 0);
  r = check_watertight(buffer_of(v, torn));
  EXPECT_FALSE(r.watertight());
  EXPECT_EQ(r.open_segments, 4u) << r.summary();
}

TEST(UvWatertight, PointsOnOnePositionAreJoinedByTheirZeroExtentTriangles) {
  // Vertex 4 is at vertex 3's position with another normal (two points of the surface that round to
  // one position): triangle (1, 2, 3) ends at 4, and two triangles with no extent in position join 3
  // and 4 point by point. Closed: each segment used once in each direction.
  std::vector<UvVertex> v = tetrahedron_vertices();
  v.push_back(v[3]);
  v.back().normal = glm::normalize(glm::vec3(0, 1, 1));
  std::vector<uint32_t> bridged = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 4, 3, 1, 4, 2, 3, 4};
  WatertightReport r = check_watertight(buffer_of(v, bridged));
  EXPECT_TRUE(r.watertight()) << r.summary();
  EXPECT_EQ(r.degenerate_triangles, 0u);
  // Without the joining triangles the two sides end at different points: open, not a mismatch.
  bridged.resize(12);
  r = check_watertight(buffer_of(v, bridged));
  EXPECT_EQ(r.open_segments, 4u) << r.summary();
  EXPECT_EQ(r.attribute_mismatches, 0u) << r.summary();
}

// The two inputs of the stress suite (AdversarialInputsAreWatertight at 10^6) that once failed.
// An eye one ulp from a vertex, depth limit 0: the vertex's edge to the icosphere's pole has
// directions 180 degrees apart, so both of its triangles are snapped, and their clips found one
// crossing and two on it (three open segments; uv_snapped_leaf.cpp).
TEST(UvWatertight, EyeOneUlpFromAVertexWithOppositeEdgeDirections) {
  test::WatertightInput in;  // run 838
  in.mesh = make_icosphere({.level = 1}).value();
  in.eye = glm::vec3(-0x1.3c6ef4p-2f, 0x1.9e377cp-1f, -0x1p-1f);
  in.options.max_subdivision_depth = 0;
  UvGenerator gen;
  UvBuffer out;
  ASSERT_TRUE(gen.generate(in.mesh, {}, in.eye, in.options, out));
  ASSERT_GT(out.stats.depth_limited, 0u);
  const WatertightReport r = check_watertight(out);
  EXPECT_TRUE(r.watertight()) << r.summary();
}

// Random normals, depth 4, 30 degrees: two clip points of one sub-triangle round to the same position
// with different normals, joined by triangles with no extent in position (two attribute mismatches
// when the check keyed points by position alone; uv_watertight.h).
// Stress run 886's input, kept as data (hex floats) rather than replayed from the RNG: the replay
// depends on libm (std::normal_distribution) and comes out differently on aarch64.
test::WatertightInput load_watertight_input(const std::string& path) {
  test::WatertightInput in;
  std::ifstream f(path);
  std::string word;
  auto hex = [&f] {
    std::string t;
    f >> t;
    return std::strtof(t.c_str(), nullptr);
  };
  size_t count = 0;
  while (f >> word) {
    if (word.starts_with("#")) {
      std::getline(f, word);
    } else if (word == "eye") {
      in.eye = {hex(), hex(), hex()};
    } else if (word == "max_subdivision_depth") {
      f >> in.options.max_subdivision_depth;
    } else if (word == "max_edge_angle_deg") {
      in.options.max_edge_angle_deg = hex();
    } else if (word == "vertices") {
      f >> count;
      for (size_t v = 0; v < count; ++v) {
        in.mesh.positions.push_back({hex(), hex(), hex()});
        in.mesh.normals.push_back({hex(), hex(), hex()});
      }
    } else if (word == "triangles") {
      f >> count;
      for (size_t i = 0; i < 3 * count; ++i) {
        uint32_t index = 0;
        f >> index;
        in.mesh.indices.push_back(index);
      }
    }
  }
  return in;
}

TEST(UvWatertight, RandomNormalsWithClipPointsOnOnePosition) {
  const test::WatertightInput in =
      load_watertight_input(std::string(ENVMAP_SOURCE_DIR) + "/tests/geometry/data/watertight_stress_run886.txt");
  ASSERT_EQ(in.mesh.positions.size(), 642u);
  ASSERT_EQ(in.mesh.triangle_count(), 1280u);
  ASSERT_EQ(in.eye, glm::vec3(0x1.d9f0f4p+0f, 0x1.3db1dap+1f, 0x1.b4e404p+1f));
  ASSERT_EQ(in.options.max_subdivision_depth, 4);
  UvGenerator gen;
  UvBuffer out;
  ASSERT_TRUE(gen.generate(in.mesh, {}, in.eye, in.options, out));
  const WatertightReport r = check_watertight(out);
  EXPECT_TRUE(r.watertight()) << r.summary();
  size_t joining = 0;  // triangles with two corners on one position but not on one point
  for (size_t t = 0; t < out.indices.size(); t += 3) {
    const UvVertex &a = out.vertices[out.indices[t]], &b = out.vertices[out.indices[t + 1]],
                   &c = out.vertices[out.indices[t + 2]];
    joining += (a.position == b.position && a.normal != b.normal) ||
               (b.position == c.position && b.normal != c.normal) || (c.position == a.position && c.normal != a.normal);
  }
  // The input was found on x86-64. GCC contracts a*b+c into fused multiply-adds on aarch64, so the
  // generator's arithmetic (and so where clip points land) differs there and the case it was kept
  // for may not arise; what every architecture must give is the watertight buffer checked above.
#if defined(__x86_64__)
  EXPECT_GT(joining, 0u) << "the case this input was kept for";
#else
  std::printf("clip points joining on one position: %zu (the case arises on x86-64)\n", joining);
#endif
}

TEST(UvWatertight, BuiltInMeshesAtAPlainPoseAreWatertight) {
  UvGenerator gen;
  UvBuffer out;
  for (const Mesh& m : {make_icosphere({.level = 3}).value(), make_smooth_cube({.subdivisions = 4}).value(),
                        make_torus({}).value(), make_uv_sphere({.rings = 8, .segments = 12}).value()}) {
    ASSERT_TRUE(gen.generate(m, {}, glm::vec3(0.6f, 1.2f, 3.2f), {}, out));
    const WatertightReport r = check_watertight(out);
    EXPECT_TRUE(r.watertight()) << r.summary();
  }
}

// Every kind of adversarial case, 40 inputs each, with its counts printed (docs/accuracy.md):
//   build/tests/uv_watertight_test --gtest_filter='*EveryCaseKind*'
TEST(UvWatertight, EveryCaseKindIsWatertight) {
  UvGenerator gen;
  UvBuffer out;
  for (int c = 0; c < test::kWatertightCaseCount; ++c) {
    const auto kind = static_cast<test::WatertightCase>(c);
    std::mt19937 rng(1100u + static_cast<unsigned>(c));
    size_t open = 0, other = 0, inputs = 0, triangles_out = 0, depth_limited = 0;
    for (int i = 0; i < 40; ++i) {
      const test::WatertightInput in = test::make_watertight_input(kind, rng, 1 + i % 3);
      const Status s = gen.generate(in.mesh, {}, in.eye, in.options, out);
      ASSERT_TRUE(s) << test::case_name(kind) << " " << i << ": " << s.error().message;
      const WatertightReport r = check_watertight(out);
      open += r.open_segments;
      other += r.overused_segments + r.same_direction + r.attribute_mismatches;
      triangles_out += out.indices.size() / 3;
      depth_limited += out.stats.depth_limited;
      ++inputs;
      EXPECT_TRUE(r.watertight()) << test::case_name(kind) << " input " << i << ": " << r.summary();
    }
    std::printf(
        "%-32s inputs %zu, output triangles %zu, depth-limited %zu: once-used segments %zu, other defects %zu\n",
        test::case_name(kind), inputs, triangles_out, depth_limited, open, other);
  }
}

}  // namespace
}  // namespace envmap
