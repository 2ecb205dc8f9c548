// The built-in meshes: documented counts, closed and consistently oriented, outward unit normals,
// shared vertices, volumes converging to the analytic ones, and parameter validation.
#include "geometry/mesh_builtin.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

namespace envmap {
namespace {

using CentreOf = std::function<glm::dvec3(const glm::dvec3& point)>;

glm::dvec3 origin(const glm::dvec3&) { return glm::dvec3(0.0); }

// The centre of the torus tube closest to `point`: normals of a torus point away from it.
CentreOf tube_centre(double major_radius) {
  return [major_radius](const glm::dvec3& p) {
    const glm::dvec3 in_plane(p.x, 0.0, p.z);
    return major_radius * glm::normalize(in_plane);
  };
}

// Every undirected edge is walked by exactly two triangles, once in each direction: the mesh is a
// closed 2-manifold (no boundary, no fins) with one consistent orientation.
::testing::AssertionResult ClosedAndConsistentlyOriented(const Mesh& mesh) {
  std::vector<uint64_t> directed;
  directed.reserve(mesh.indices.size());
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    for (size_t e = 0; e < 3; ++e) {
      const uint32_t a = mesh.indices[3 * t + e], b = mesh.indices[3 * t + (e + 1) % 3];
      if (a == b) return ::testing::AssertionFailure() << "triangle " << t << " repeats vertex " << a;
      directed.push_back((uint64_t{a} << 32) | b);
    }
  std::sort(directed.begin(), directed.end());
  if (auto dup = std::adjacent_find(directed.begin(), directed.end()); dup != directed.end())
    return ::testing::AssertionFailure() << "directed edge " << (*dup >> 32) << "->" << (*dup & 0xffffffffu)
                                         << " is walked twice: inconsistent orientation or a non-manifold edge";
  for (uint64_t e : directed) {
    const uint64_t reverse = (e << 32) | (e >> 32);
    if (!std::binary_search(directed.begin(), directed.end(), reverse))
      return ::testing::AssertionFailure()
             << "edge " << (e >> 32) << "->" << (e & 0xffffffffu) << " has no opposite: the mesh has a boundary";
  }
  return ::testing::AssertionSuccess();
}

size_t undirected_edge_count(const Mesh& mesh) { return mesh.indices.size() / 2; }  // closed manifold

// Unit length, pointing away from the centre, and agreeing with each triangle's winding.
::testing::AssertionResult OutwardUnitNormals(const Mesh& mesh, const CentreOf& centre_of) {
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const glm::dvec3 p(mesh.positions[v]), n(mesh.normals[v]);
    if (std::abs(glm::length(n) - 1.0) > 1e-6)
      return ::testing::AssertionFailure() << "vertex " << v << ": |normal| = " << glm::length(n);
    if (!(glm::dot(n, p - centre_of(p)) > 0.0))
      return ::testing::AssertionFailure() << "vertex " << v << ": normal points inwards";
  }
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t* i = &mesh.indices[3 * t];
    const glm::dvec3 a(mesh.positions[i[0]]), b(mesh.positions[i[1]]), c(mesh.positions[i[2]]);
    const glm::dvec3 face = glm::cross(b - a, c - a);
    if (!(glm::length(face) > 0.0)) return ::testing::AssertionFailure() << "triangle " << t << " has zero area";
    // The centre behind a triangle: the mean of its vertices' centres (for a coarse torus the centre
    // nearest the centroid can lie on the wrong side of the polygonal tube).
    const glm::dvec3 centroid = (a + b + c) / 3.0;
    const glm::dvec3 centre = (centre_of(a) + centre_of(b) + centre_of(c)) / 3.0;
    if (!(glm::dot(face, centroid - centre) > 0.0))
      return ::testing::AssertionFailure() << "triangle " << t << " is clockwise seen from outside";
    const glm::dvec3 vertex_normals =
        glm::dvec3(mesh.normals[i[0]]) + glm::dvec3(mesh.normals[i[1]]) + glm::dvec3(mesh.normals[i[2]]);
    if (!(glm::dot(face, vertex_normals) > 0.0))
      return ::testing::AssertionFailure() << "triangle " << t << " winds against its vertex normals";
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult NoDuplicatePositions(const Mesh& mesh) {
  std::vector<std::tuple<float, float, float>> sorted;
  for (const glm::vec3& p : mesh.positions) sorted.emplace_back(p.x, p.y, p.z);
  std::sort(sorted.begin(), sorted.end());
  if (auto dup = std::adjacent_find(sorted.begin(), sorted.end()); dup != sorted.end())
    return ::testing::AssertionFailure() << "position (" << std::get<0>(*dup) << ", " << std::get<1>(*dup) << ", "
                                         << std::get<2>(*dup) << ") appears twice";
  return ::testing::AssertionSuccess();
}

// Divergence theorem: the sum of the signed volumes of the tetrahedra (origin, a, b, c).
double enclosed_volume(const Mesh& mesh) {
  double six_volume = 0.0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t* i = &mesh.indices[3 * t];
    six_volume += glm::dot(glm::dvec3(mesh.positions[i[0]]),
                           glm::cross(glm::dvec3(mesh.positions[i[1]]), glm::dvec3(mesh.positions[i[2]])));
  }
  return six_volume / 6.0;
}

double sphere_volume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }
double torus_volume(double major, double minor) {
  return 2.0 * std::numbers::pi * std::numbers::pi * major * minor * minor;
}

// What every built-in promises, checked on one mesh.
void ExpectWellFormed(const Mesh& mesh, size_t triangles, size_t vertices, long euler, const CentreOf& centre_of) {
  ASSERT_TRUE(validate_mesh(mesh).ok()) << validate_mesh(mesh).error().message;
  EXPECT_EQ(mesh.triangle_count(), triangles);
  EXPECT_EQ(mesh.vertex_count(), vertices);
  EXPECT_TRUE(ClosedAndConsistentlyOriented(mesh));
  EXPECT_TRUE(OutwardUnitNormals(mesh, centre_of));
  EXPECT_TRUE(NoDuplicatePositions(mesh));
  const long v = static_cast<long>(mesh.vertex_count()), e = static_cast<long>(undirected_edge_count(mesh)),
             f = static_cast<long>(mesh.triangle_count());
  EXPECT_EQ(v - e + f, euler) << "Euler characteristic";
}

Mesh must(Result<Mesh> r) {
  if (!r) ADD_FAILURE() << r.error().message;
  return r ? std::move(r).value() : Mesh{};
}

// ---- UV sphere -----------------------------------------------------------------------------------

TEST(UvSphere, CountsTopologyAndNormals) {
  for (auto [rings, segments] : std::vector<std::pair<int, int>>{{2, 3}, {2, 7}, {3, 3}, {5, 8}, {16, 32}, {33, 17}}) {
    SCOPED_TRACE(testing::Message() << "rings " << rings << " segments " << segments);
    const Mesh mesh = must(make_uv_sphere({.rings = rings, .segments = segments, .radius = 2.5f}));
    const auto r = static_cast<size_t>(rings), s = static_cast<size_t>(segments);
    ExpectWellFormed(mesh, 2 * s * (r - 1), s * (r - 1) + 2, 2, origin);
    for (const glm::vec3& p : mesh.positions) EXPECT_NEAR(glm::length(p), 2.5f, 1e-5f);
  }
}

TEST(UvSphere, PolesAreSingleVerticesOnTheYAxis) {
  const Mesh mesh = must(make_uv_sphere({.rings = 4, .segments = 6}));
  EXPECT_EQ(std::count(mesh.positions.begin(), mesh.positions.end(), glm::vec3(0, 1, 0)), 1);
  EXPECT_EQ(std::count(mesh.positions.begin(), mesh.positions.end(), glm::vec3(0, -1, 0)), 1);
}

TEST(UvSphere, VolumeConvergesToTheBall) {
  const double exact = sphere_volume(1.0);
  const double coarse = enclosed_volume(must(make_uv_sphere({.rings = 16, .segments = 32})));
  const double fine = enclosed_volume(must(make_uv_sphere({.rings = 128, .segments = 256})));
  // Inscribed: always below; the error falls with the square of the edge length.
  EXPECT_LT(coarse, exact);
  EXPECT_LT(fine, exact);
  EXPECT_NEAR(fine, exact, 1e-3 * exact);
  EXPECT_LT(exact - fine, (exact - coarse) / 32.0);
}

TEST(UvSphere, RejectsBadParameters) {
  const auto message = [](const UvSphereParams& p) {
    Result<Mesh> r = make_uv_sphere(p);
    return r ? std::string("ok") : r.error().message;
  };
  EXPECT_EQ(message({.rings = 1, .segments = 8}), "uv sphere: rings must be at least 2 (got 1)");
  EXPECT_EQ(message({.rings = 8, .segments = 2}), "uv sphere: segments must be at least 3 (got 2)");
  EXPECT_EQ(message({.rings = -5, .segments = 8}), "uv sphere: rings must be at least 2 (got -5)");
  EXPECT_EQ(message({.rings = 8, .segments = 8, .radius = 0.0f}),
            "uv sphere: radius must be positive and finite (got 0)");
  EXPECT_EQ(message({.rings = 8, .segments = 8, .radius = -1.0f}),
            "uv sphere: radius must be positive and finite (got -1)");
  EXPECT_EQ(message({.rings = 8, .segments = 8, .radius = std::nanf("")}).substr(0, 43),
            "uv sphere: radius must be positive and fini");
  EXPECT_EQ(message({.rings = 100000, .segments = 100000}),
            "uv sphere: 19999800000 triangles, more than the built-in limit of 33554432");
}

TEST(UvSphereWithTriangles, MatchesTheDocumentedCounts) {
  EXPECT_EQ(must(make_uv_sphere_with_triangles(1)).triangle_count(), 6u);
  EXPECT_EQ(must(make_uv_sphere_with_triangles(6)).triangle_count(), 6u);
  EXPECT_EQ(must(make_uv_sphere_with_triangles(1000)).triangle_count(), 990u);
  EXPECT_EQ(must(make_uv_sphere_with_triangles(10000)).triangle_count(), 10000u);
  EXPECT_EQ(must(make_uv_sphere_with_triangles(100000)).triangle_count(), 99856u);
  const Mesh million = must(make_uv_sphere_with_triangles(1000000, 3.0f));
  EXPECT_EQ(million.triangle_count(), 1000000u);
  EXPECT_TRUE(validate_mesh(million).ok());
  EXPECT_NEAR(glm::length(million.positions[12345]), 3.0f, 1e-5f);
}

TEST(UvSphereWithTriangles, StaysCloseToTheRequestEverywhere) {
  for (size_t approx = 6; approx < 200000; approx = approx * 5 / 4 + 1) {
    const Mesh mesh = must(make_uv_sphere_with_triangles(approx));
    const double error = std::abs(static_cast<double>(mesh.triangle_count()) - static_cast<double>(approx));
    // Documented: within rings - 1, and rings is about (1 + sqrt(1 + approx)) / 2.
    EXPECT_LE(error, std::sqrt(static_cast<double>(approx)) / 2.0 + 1.0) << "approx " << approx;
  }
}

TEST(UvSphereWithTriangles, RejectsZeroAndHugeRequests) {
  Result<Mesh> zero = make_uv_sphere_with_triangles(0);
  ASSERT_FALSE(zero);
  EXPECT_EQ(zero.error().message, "uv sphere: the requested triangle count must be positive");
  Result<Mesh> huge = make_uv_sphere_with_triangles(kMaxBuiltinTriangles + 1);
  ASSERT_FALSE(huge);
  EXPECT_EQ(huge.error().message, "uv sphere: requested 33554433 triangles, more than the built-in limit of 33554432");
}

// ---- icosphere -----------------------------------------------------------------------------------

TEST(Icosphere, CountsTopologyAndNormals) {
  for (int level = 0; level <= 5; ++level) {
    SCOPED_TRACE(testing::Message() << "level " << level);
    const Mesh mesh = must(make_icosphere({.level = level, .radius = 0.5f}));
    const size_t four_to_level = size_t{1} << (2 * level);
    ExpectWellFormed(mesh, 20 * four_to_level, 10 * four_to_level + 2, 2, origin);
    for (const glm::vec3& p : mesh.positions) ASSERT_NEAR(glm::length(p), 0.5f, 1e-6f);
  }
}

TEST(Icosphere, NormalsAreTheExactRadialDirection) {
  const Mesh mesh = must(make_icosphere({.level = 3, .radius = 7.0f}));
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const glm::dvec3 exact = glm::normalize(glm::dvec3(mesh.positions[v]));
    // Rounded once from double: within half a float ulp per component, about 6e-8.
    EXPECT_LT(glm::length(glm::dvec3(mesh.normals[v]) - exact), 2e-7) << "vertex " << v;
  }
}

TEST(Icosphere, VolumeConvergesToTheBall) {
  const double exact = sphere_volume(1.0);
  const double level2 = enclosed_volume(must(make_icosphere({.level = 2})));
  const double level5 = enclosed_volume(must(make_icosphere({.level = 5})));
  EXPECT_LT(level5, exact);
  EXPECT_NEAR(level5, exact, 1e-3 * exact);
  // Three halvings of the edge: about 64x less error.
  EXPECT_LT(exact - level5, (exact - level2) / 40.0);
}

TEST(Icosphere, RejectsBadParameters) {
  Result<Mesh> negative = make_icosphere({.level = -1});
  ASSERT_FALSE(negative);
  EXPECT_EQ(negative.error().message, "icosphere: level must be in [0, 10] (got -1)");
  Result<Mesh> deep = make_icosphere({.level = 11});
  ASSERT_FALSE(deep);
  EXPECT_EQ(deep.error().message, "icosphere: level must be in [0, 10] (got 11)");
  Result<Mesh> inf = make_icosphere({.level = 1, .radius = INFINITY});
  ASSERT_FALSE(inf);
  EXPECT_EQ(inf.error().message, "icosphere: radius must be positive and finite (got inf)");
}

// ---- torus ---------------------------------------------------------------------------------------

TEST(Torus, CountsTopologyAndNormals) {
  for (auto [around, tube] : std::vector<std::pair<int, int>>{{3, 3}, {4, 7}, {64, 32}, {17, 40}}) {
    SCOPED_TRACE(testing::Message() << "major_segments " << around << " minor_segments " << tube);
    const Mesh mesh = must(
        make_torus({.major_radius = 2.0f, .minor_radius = 0.5f, .major_segments = around, .minor_segments = tube}));
    const auto n = static_cast<size_t>(around), m = static_cast<size_t>(tube);
    ExpectWellFormed(mesh, 2 * n * m, n * m, 0, tube_centre(2.0));
    for (const glm::vec3& p : mesh.positions) {
      const glm::dvec3 q(p);
      EXPECT_NEAR(glm::length(q - tube_centre(2.0)(q)), 0.5, 1e-6);
      EXPECT_NEAR(glm::length(glm::dvec2(q.x, q.z)), 2.0, 0.5 + 1e-6);
    }
  }
}

TEST(Torus, VolumeConvergesToTheAnalyticValue) {
  const double exact = torus_volume(1.5, 0.5);
  const double fine = enclosed_volume(
      must(make_torus({.major_radius = 1.5f, .minor_radius = 0.5f, .major_segments = 256, .minor_segments = 128})));
  EXPECT_NEAR(fine, exact, 1e-3 * exact);
}

TEST(Torus, RejectsBadParameters) {
  const auto message = [](const TorusParams& p) {
    Result<Mesh> r = make_torus(p);
    return r ? std::string("ok") : r.error().message;
  };
  EXPECT_EQ(message({.major_radius = 1.0f, .minor_radius = 1.0f}),
            "torus: minor_radius (1) must be less than major_radius (1)");
  EXPECT_EQ(message({.major_radius = 1.0f, .minor_radius = 0.0f}),
            "torus: minor_radius must be positive and finite (got 0)");
  EXPECT_EQ(message({.major_radius = -1.0f}), "torus: major_radius must be positive and finite (got -1)");
  EXPECT_EQ(message({.major_segments = 2}), "torus: major_segments must be at least 3 (got 2)");
  EXPECT_EQ(message({.minor_segments = 0}), "torus: minor_segments must be at least 3 (got 0)");
  EXPECT_EQ(message({.major_radius = 3e38f, .minor_radius = 1e38f}),
            "torus: major_radius + minor_radius overflows float");
  EXPECT_EQ(message({}), "ok");
}

// ---- smooth cube ---------------------------------------------------------------------------------

TEST(SmoothCube, CountsTopologyAndNormals) {
  for (int n : {1, 2, 3, 8, 25}) {
    SCOPED_TRACE(testing::Message() << "subdivisions " << n);
    const Mesh mesh = must(make_smooth_cube({.subdivisions = n, .half_size = 1.5f}));
    const auto s = static_cast<size_t>(n);
    ExpectWellFormed(mesh, 12 * s * s, 6 * s * s + 2, 2, origin);
  }
}

TEST(SmoothCube, PositionsLieOnTheCubeAndNormalsAreRadial) {
  const Mesh mesh = must(make_smooth_cube({.subdivisions = 4, .half_size = 2.0f}));
  int corners = 0;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const glm::vec3 p = mesh.positions[v];
    const float largest = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    EXPECT_FLOAT_EQ(largest, 2.0f) << "vertex " << v << " is off the surface";
    EXPECT_LT(glm::length(glm::dvec3(mesh.normals[v]) - glm::normalize(glm::dvec3(p))), 2e-7);
    if (std::abs(p.x) == 2.0f && std::abs(p.y) == 2.0f && std::abs(p.z) == 2.0f) ++corners;
  }
  EXPECT_EQ(corners, 8);
}

TEST(SmoothCube, EnclosesTheCubeExactly) {
  for (int n : {1, 5}) {
    const Mesh mesh = must(make_smooth_cube({.subdivisions = n, .half_size = 0.5f}));
    EXPECT_NEAR(enclosed_volume(mesh), 1.0, 1e-6);
  }
}

TEST(SmoothCube, RejectsBadParameters) {
  Result<Mesh> zero = make_smooth_cube({.subdivisions = 0});
  ASSERT_FALSE(zero);
  EXPECT_EQ(zero.error().message, "smooth cube: subdivisions must be at least 1 (got 0)");
  Result<Mesh> flat = make_smooth_cube({.subdivisions = 2, .half_size = 0.0f});
  ASSERT_FALSE(flat);
  EXPECT_EQ(flat.error().message, "smooth cube: half_size must be positive and finite (got 0)");
  Result<Mesh> huge = make_smooth_cube({.subdivisions = 5000});
  ASSERT_FALSE(huge);
  EXPECT_EQ(huge.error().message, "smooth cube: 300000000 triangles, more than the built-in limit of 33554432");
}

}  // namespace
}  // namespace envmap
