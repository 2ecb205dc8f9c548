// Numerical stress for the whole UV generator: reflections, culling, subdivision, clipping and UVs on
// built-in meshes under random transforms (scales 1e-6 to 1e6) and adversarial eyes — far, grazing
// (in a vertex's tangent plane), almost touching the surface — with and without culling and box
// projection. Runs until ENVMAP_STRESS_TRIANGLES mesh triangles have been processed (default 100000;
// `scripts/dev stress` runs 10^6). Each buffer must be well formed (test::buffer_problem: finite, UVs
// in their faces, q > 0, projective consistent with affine, grouped by face) and, without culling,
// tile the mesh: output area equals input area within 1e-5 relative. A second run, as many mesh
// triangles again, draws the adversarial inputs of watertight_cases.h ( wild normal fields, eyes
// on the surface, reflections tied on cube edges and corners) and requires every buffer to be
// watertight (geometry/uv_watertight.h): tiling by area does not see T-junctions.
#include <cstdlib>
#include <random>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"
#include "geometry/uv_watertight.h"
#include "uv_checks.h"
#include "watertight_cases.h"

namespace envmap {
namespace {

size_t stress_count() {
  if (const char* env = std::getenv("ENVMAP_STRESS_TRIANGLES")) return std::strtoull(env, nullptr, 10);
  return 100000;
}

std::vector<Mesh> meshes() {
  std::vector<Mesh> out;
  for (int level = 0; level <= 3; ++level) out.push_back(make_icosphere({.level = level}).value());
  out.push_back(
      make_torus({.major_radius = 1.0f, .minor_radius = 0.3f, .major_segments = 24, .minor_segments = 12}).value());
  out.push_back(make_smooth_cube({.subdivisions = 3}).value());
  out.push_back(make_uv_sphere({.rings = 8, .segments = 12}).value());
  return out;
}

TEST(UvGeneratorStress, RandomTransformsAndAdversarialEyes) {
  const size_t target = stress_count();
  const std::vector<Mesh> all = meshes();
  std::mt19937 rng(1213);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::normal_distribution<float> g;
  UvGenerator gen;
  UvBuffer out;
  size_t triangles = 0, runs = 0;
  uint64_t clipped = 0, subdivided = 0, depth_limited = 0;
  while (triangles < target) {
    const Mesh& m = all[runs % all.size()];
    const float scale = std::pow(10.0f, 6.0f * u(rng));
    const glm::vec3 axis = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
    glm::mat4 model = glm::translate(glm::mat4(1.0f), scale * glm::vec3(u(rng), u(rng), u(rng)));
    model = glm::rotate(model, 3.0f * u(rng), axis);
    model = glm::scale(model, scale * glm::vec3(1.0f + 0.5f * u(rng), 1.0f + 0.5f * u(rng), 1.0f + 0.5f * u(rng)));
    const ObjectTransform xf = ObjectTransform::from_model(model).value();

    // Pick the eye: far away, grazing a vertex, or almost touching one.
    const size_t v = static_cast<size_t>(rng() % m.vertex_count());
    const glm::vec3 x = glm::vec3(model * glm::vec4(m.positions[v], 1.0f));
    const glm::vec3 n = glm::normalize(xf.normal_matrix() * m.normals[v]);
    const glm::vec3 tangent = glm::normalize(glm::cross(n, axis));
    glm::vec3 eye;
    switch (runs % 3) {
      case 0:
        eye = glm::vec3(model[3]) +
              scale * (2.0f + 8.0f * std::fabs(u(rng))) * glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
        break;
      case 1: eye = x + scale * (0.5f + std::fabs(u(rng))) * tangent + scale * 1e-4f * u(rng) * n; break;
      default: eye = x + scale * (1e-3f + 1e-2f * std::fabs(u(rng))) * n + scale * 1e-3f * u(rng) * tangent; break;
    }
    UvOptions o;
    o.cull_backfaces = runs % 2 == 1;
    o.max_edge_angle_deg = runs % 5 == 0 ? 30.0f : 90.0f;
    if (runs % 4 >= 2) {
      const glm::vec3 c(model[3]);
      o.box_projection =
          BoxProjection{c - glm::vec3(6.0f * scale), c + glm::vec3(6.0f * scale), c + glm::vec3(0.3f * scale)};
    }
    const Status s = gen.generate(m, xf, eye, o, out);
    ASSERT_TRUE(s) << "run " << runs << ": " << s.error().message;
    ASSERT_EQ(test::buffer_problem(out), "") << "run " << runs;
    if (!o.cull_backfaces) {
      double in_area = 0;
      for (size_t t = 0; t < m.triangle_count(); ++t) {
        auto p = [&](int k) {
          return glm::dvec3(glm::vec3(model * glm::vec4(m.positions[m.indices[3 * t + static_cast<size_t>(k)]], 1.0f)));
        };
        in_area += test::triangle_area(p(0), p(1), p(2));
      }
      ASSERT_NEAR(test::buffer_area(out), in_area, 1e-5 * in_area) << "run " << runs;
    }
    clipped += out.stats.clipped;
    subdivided += out.stats.subdivided;
    depth_limited += out.stats.depth_limited;
    triangles += m.triangle_count();
    ++runs;
  }
  std::printf("runs %zu, mesh triangles %zu, clipped %llu, subdivided %llu, depth-limited %llu\n", runs, triangles,
              static_cast<unsigned long long>(clipped), static_cast<unsigned long long>(subdivided),
              static_cast<unsigned long long>(depth_limited));
  EXPECT_GT(clipped, 0u);
  EXPECT_GT(subdivided, 0u);
}

TEST(UvGeneratorStress, AdversarialInputsAreWatertight) {
  const size_t target = stress_count();
  std::mt19937 rng(test::kWatertightStressSeed);
  UvGenerator gen;
  UvBuffer out;
  size_t triangles = 0, runs = 0;
  uint64_t triangles_out = 0, depth_limited = 0;
  while (triangles < target) {
    const auto kind = static_cast<test::WatertightCase>(runs % test::kWatertightCaseCount);
    const test::WatertightInput in = test::next_stress_watertight_input(rng, runs);
    const Status s = gen.generate(in.mesh, {}, in.eye, in.options, out);
    ASSERT_TRUE(s) << "run " << runs << " (" << test::case_name(kind) << "): " << s.error().message;
    ASSERT_EQ(test::buffer_problem(out), "") << "run " << runs << " (" << test::case_name(kind) << ")";
    const WatertightReport r = check_watertight(out);
    ASSERT_TRUE(r.watertight()) << "run " << runs << " (" << test::case_name(kind) << "): " << r.summary();
    triangles += in.mesh.triangle_count();
    triangles_out += out.stats.triangles_out;
    depth_limited += out.stats.depth_limited;
    ++runs;
  }
  std::printf("runs %zu, mesh triangles %zu, output triangles %llu, depth-limited %llu: all watertight\n", runs,
              triangles, static_cast<unsigned long long>(triangles_out),
              static_cast<unsigned long long>(depth_limited));
  EXPECT_GT(depth_limited, 0u) << "the cases should reach the depth limit";
}

}  // namespace
}  // namespace envmap
