#include "geometry/uv_generator.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/mesh_builtin.h"
#include "uv_checks.h"

namespace envmap {
namespace {

using test::buffer_area;
using test::buffer_problem;

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

Mesh sphere(int level = 3) { return make_icosphere({.level = level, .radius = 1.0f}).value(); }

double mesh_area(const Mesh& m, const glm::mat4& model = glm::mat4(1.0f)) {
  double sum = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    auto p = [&](int k) { return glm::dvec3(glm::vec3(model * glm::vec4(m.positions[m.indices[3 * t + k]], 1.0f))); };
    sum += test::triangle_area(p(0), p(1), p(2));
  }
  return sum;
}

Status generate(const Mesh& m, glm::vec3 eye, const UvOptions& o, UvBuffer& out, const ObjectTransform& xf = {}) {
  UvGenerator g;
  return g.generate(m, xf, eye, o, out);
}

TEST(UvGenerator, SphereGivesAWellFormedBufferThatTilesTheMesh) {
  const Mesh m = sphere();
  UvBuffer b;
  ASSERT_TRUE(generate(m, kEye, {}, b));
  EXPECT_EQ(buffer_problem(b), "");
  EXPECT_EQ(b.stats.triangles_in, m.triangle_count());
  EXPECT_EQ(b.stats.culled, 0u);
  EXPECT_GT(b.stats.clipped, 0u);
  EXPECT_GT(b.stats.single_face, b.stats.clipped);
  EXPECT_NEAR(buffer_area(b), mesh_area(m), 1e-5 * mesh_area(m));
  uint64_t per_face = 0;
  for (uint64_t n : b.stats.triangles_per_face) per_face += n;
  EXPECT_EQ(per_face, b.stats.triangles_out);
}

TEST(UvGenerator, VerticesCarryTheirReflectionsFaceAndSt) {
  const Mesh m = sphere(2);
  UvBuffer b;
  ASSERT_TRUE(generate(m, kEye, {}, b));
  // Output vertices [0, n) are the mesh's own vertices on their own face, shared by every
  // fast-path triangle: one reflection per vertex.
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const UvVertex& o = b.vertices[v];
    EXPECT_EQ(o.position, m.positions[v]);
    const glm::vec3 r = reflect_eye(m.positions[v], glm::normalize(m.normals[v]), kEye);
    const CubeFace f = select_face(r);
    ASSERT_EQ(o.face, static_cast<uint32_t>(face_index(f))) << "vertex " << v;
    const glm::vec2 uv = b.layout.atlas_uv(f, face_st(f, r));
    EXPECT_NEAR(o.uv.x, uv.x, 1e-6f);
    EXPECT_NEAR(o.uv.y, uv.y, 1e-6f);
    EXPECT_NEAR(o.uvq.z, face_major(f, glm::normalize(r)), 1e-6f);
  }
  EXPECT_LT(b.vertices.size(), 3 * b.stats.triangles_out) << "fast-path triangles should share vertices";
}

TEST(UvGenerator, BackFaceCullingDropsTrianglesFacingAway) {
  const Mesh m = sphere();
  UvOptions o;
  o.cull_backfaces = true;
  UvBuffer b;
  ASSERT_TRUE(generate(m, kEye, o, b));
  EXPECT_EQ(buffer_problem(b), "");
  EXPECT_GT(b.stats.culled, m.triangle_count() / 3);
  EXPECT_LT(b.stats.culled, m.triangle_count() * 2 / 3);
  for (size_t t = 0; t < b.indices.size(); t += 3) {
    const glm::vec3 p0 = b.vertices[b.indices[t]].position;
    const glm::vec3 g =
        glm::cross(b.vertices[b.indices[t + 1]].position - p0, b.vertices[b.indices[t + 2]].position - p0);
    EXPECT_GE(glm::dot(g, kEye - p0), -1e-6f);
  }
  UvBuffer all;
  ASSERT_TRUE(generate(m, kEye, {}, all));
  EXPECT_LT(b.vertices.size(), all.vertices.size()) << "vertices only culled triangles use are left out";
}

TEST(UvGenerator, ObjectTransformMovesPositionsAndNormals) {
  const Mesh m = sphere(2);
  const glm::mat4 model =
      glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(0.5f, -0.2f, 0.1f)), glm::vec3(2.0f, 1.0f, 0.5f));
  const ObjectTransform xf = ObjectTransform::from_model(model).value();
  UvBuffer b;
  ASSERT_TRUE(generate(m, glm::vec3(1, 2, 6), {}, b, xf));
  EXPECT_EQ(buffer_problem(b), "");
  const glm::vec3 world = glm::vec3(model * glm::vec4(m.positions[7], 1.0f));
  EXPECT_NEAR(glm::length(b.vertices[7].position - world), 0.0f, 1e-5f);
  const glm::vec3 n = glm::normalize(xf.normal_matrix() * m.normals[7]);
  EXPECT_NEAR(glm::length(b.vertices[7].normal - n), 0.0f, 1e-5f);
  EXPECT_NEAR(buffer_area(b), mesh_area(m, model), 1e-5 * mesh_area(m, model));
}

TEST(UvGenerator, WideReflectionsAreSubdividedWithTrueReflections) {
  // An octahedron-like coarse sphere seen from close by: its edges' reflections span more than 90°.
  const Mesh m = sphere(0);
  UvBuffer b;
  ASSERT_TRUE(generate(m, glm::vec3(0.3f, 0.4f, 1.6f), {}, b));
  EXPECT_EQ(buffer_problem(b), "");
  EXPECT_GT(b.stats.subdivided, 0u);
  EXPECT_NEAR(buffer_area(b), mesh_area(m), 1e-5 * mesh_area(m));
  // A finer angle limit subdivides more.
  UvOptions fine;
  fine.max_edge_angle_deg = 20.0f;
  UvBuffer f;
  ASSERT_TRUE(generate(m, glm::vec3(0.3f, 0.4f, 1.6f), fine, f));
  EXPECT_EQ(buffer_problem(f), "");
  EXPECT_GT(f.stats.triangles_out, b.stats.triangles_out);
}

TEST(UvGenerator, DepthLimitKeepsOutputFinite) {
  const Mesh m = sphere(0);
  UvOptions o;
  o.max_subdivision_depth = 0;
  UvBuffer b;
  ASSERT_TRUE(generate(m, glm::vec3(0.3f, 0.4f, 1.6f), o, b));
  EXPECT_EQ(buffer_problem(b), "");
  EXPECT_GT(b.stats.depth_limited, 0u);
  EXPECT_NEAR(buffer_area(b), mesh_area(m), 1e-5 * mesh_area(m));
}

// A crease: one vertex's normal faces the eye (it reflects back along l), the next lies almost in
// its tangent plane (it reflects nearly along -l): reflections 150+ degrees apart. Subdivided, or
// at depth 0 snapped to one face, never NaN, and the mesh still tiled.
TEST(UvGenerator, NearlyAntipodalReflectionsStayFinite) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.normals = {{0, 0, 1}, {1, 0, 0.1f}, {0, 0.2f, 1}};
  m.indices = {0, 1, 2};
  const glm::vec3 eye(0.0f, 0.0f, 2.0f);
  for (int depth : {4, 0}) {
    UvOptions o;
    o.max_subdivision_depth = depth;
    UvBuffer b;
    ASSERT_TRUE(generate(m, eye, o, b));
    EXPECT_EQ(buffer_problem(b), "") << "depth " << depth;
    EXPECT_NEAR(buffer_area(b), 0.5, 1e-6);
    if (depth == 0) {
      EXPECT_GT(b.stats.depth_limited, 0u);
    } else {
      EXPECT_GT(b.stats.subdivided, 0u);
    }
  }
}

TEST(UvGenerator, BoxProjectionUsesTheCorrectedDirection) {
  const Mesh m = sphere(2);
  UvOptions o;
  o.box_projection = BoxProjection{glm::vec3(-5), glm::vec3(5), glm::vec3(0)};
  UvBuffer b;
  ASSERT_TRUE(generate(m, kEye, o, b));
  EXPECT_EQ(buffer_problem(b), "");
  glm::vec3 d;
  ASSERT_TRUE(lookup_direction(m.positions[3], glm::normalize(m.normals[3]), kEye, &*o.box_projection, d));
  const CubeFace f = select_face(d);
  EXPECT_EQ(b.vertices[3].face, static_cast<uint32_t>(face_index(f)));
  const glm::vec2 uv = b.layout.atlas_uv(f, face_st(f, d));
  EXPECT_NEAR(b.vertices[3].uv.x, uv.x, 1e-6f);
  EXPECT_NEAR(b.vertices[3].uv.y, uv.y, 1e-6f);
}

TEST(UvGenerator, EveryLayoutKeepsUvsInsideTheFaces) {
  for (AtlasArrangement a :
       {AtlasArrangement::Grid3x2, AtlasArrangement::Strip6x1, AtlasArrangement::HorizontalCross}) {
    UvOptions o;
    o.layout.arrangement = a;
    o.layout.face_size = 256;
    o.layout.gutter = 4;
    UvBuffer b;
    ASSERT_TRUE(generate(sphere(), kEye, o, b));
    EXPECT_EQ(buffer_problem(b), "") << arrangement_name(a);
  }
}

TEST(UvGenerator, GeneratorIsReusable) {
  UvGenerator g;
  UvBuffer a, b;
  ASSERT_TRUE(g.generate(sphere(3), {}, kEye, {}, a));
  ASSERT_TRUE(g.generate(sphere(1), {}, kEye, {}, b));
  ASSERT_TRUE(g.generate(sphere(3), {}, kEye, {}, b));
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.vertices.size(), b.vertices.size());
}

// ---- Bad input: a clear error naming the element, and an empty buffer -----------------------
void expect_error(const Mesh& m, glm::vec3 eye, const UvOptions& o, const std::string& needle) {
  UvBuffer b;
  b.vertices.resize(3);
  const Status s = generate(m, eye, o, b);
  ASSERT_FALSE(s) << "expected an error containing '" << needle << "'";
  EXPECT_NE(s.error().message.find(needle), std::string::npos) << s.error().message;
  EXPECT_TRUE(b.vertices.empty() && b.indices.empty());
}

Mesh triangle() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  m.indices = {0, 1, 2};
  return m;
}

TEST(UvGeneratorErrors, NameTheElement) {
  const glm::vec3 eye(0.2f, 0.2f, 2.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  Mesh m = triangle();
  m.indices = {0, 1, 2, 0, 2, 9};
  expect_error(m, eye, {}, "triangle 1: index 9 out of range (mesh has 3 vertices)");
  m = triangle();
  m.positions[1].y = nan;
  expect_error(m, eye, {}, "vertex 1: position is not finite");
  m = triangle();
  m.positions[2].x = inf;
  expect_error(m, eye, {}, "vertex 2: position is not finite");
  m = triangle();
  m.normals[2] = glm::vec3(0.0f);
  expect_error(m, eye, {}, "vertex 2: normal is zero");
  m = triangle();
  m.normals[0].z = nan;
  expect_error(m, eye, {}, "vertex 0: normal is not finite");
  m = triangle();
  expect_error(m, m.positions[1], {}, "vertex 1: the eye coincides with the vertex");
  m = triangle();
  m.normals.pop_back();
  expect_error(m, eye, {}, "3 positions but 2 normals");
  m = triangle();
  m.indices.push_back(0);
  expect_error(m, eye, {}, "not a multiple of 3");
  expect_error(triangle(), glm::vec3(nan, 0, 0), {}, "eye position is not finite");
  UvOptions o;
  o.max_edge_angle_deg = 120.0f;
  expect_error(triangle(), eye, o, "max_edge_angle_deg");
  o = {};
  o.max_subdivision_depth = 9;
  expect_error(triangle(), eye, o, "max_subdivision_depth");
  o = {};
  o.layout.face_size = 0;
  expect_error(triangle(), eye, o, "face size");
  o = {};
  o.box_projection = BoxProjection{glm::vec3(1), glm::vec3(-1), glm::vec3(0)};
  expect_error(triangle(), eye, o, "box projection");
}

TEST(UvGeneratorErrors, TinyButNonZeroNormalsAndDistancesAreFine) {
  Mesh m = triangle();
  m.normals[0] = glm::vec3(0, 0, 1e-30f);  // normalises after scaling, no underflow to zero
  UvBuffer b;
  ASSERT_TRUE(generate(m, m.positions[0] + glm::vec3(0, 0, 1e-30f), {}, b));
  EXPECT_EQ(buffer_problem(b), "");
}

}  // namespace
}  // namespace envmap
