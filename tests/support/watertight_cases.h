// The adversarial inputs of the watertightness tests: closed meshes with per-vertex data
// that make neighbouring triangles disagree as much as they can about a shared edge — wild normal
// fields, eyes on the surface, reflections exactly on cube edges and corners. Each case is a closed
// built-in mesh (check_watertight's precondition), an eye and options without culling.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include <glm/geometric.hpp>

#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"

namespace envmap::test {

enum class WatertightCase { TangentNormals, RandomNormals, EyeOnEdgeMidpoint, EyeOnVertex, CubeEdgeAndCornerTies };
inline constexpr int kWatertightCaseCount = 5;

inline const char* case_name(WatertightCase c) {
  switch (c) {
    case WatertightCase::TangentNormals: return "tangent-field normals";
    case WatertightCase::RandomNormals: return "random normals";
    case WatertightCase::EyeOnEdgeMidpoint: return "eye on an edge midpoint";
    case WatertightCase::EyeOnVertex: return "eye on a vertex (1 ulp off)";
    case WatertightCase::CubeEdgeAndCornerTies: return "ties on cube edges and corners";
  }
  return "?";
}

struct WatertightInput {
  Mesh mesh;
  glm::vec3 eye{0.0f};
  UvOptions options;
};

// One input of kind `c`, drawn from `rng`; `level` sets the mesh's size (icosphere level 0..4).
inline WatertightInput make_watertight_input(WatertightCase c, std::mt19937& rng, int level) {
  std::normal_distribution<float> g;
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  auto gauss3 = [&] { return glm::vec3(g(rng), g(rng), g(rng)); };
  auto unit = [&] { return glm::normalize(gauss3()); };
  WatertightInput in;
  in.mesh = make_icosphere({.level = level}).value();
  in.eye = (2.0f + 4.0f * u(rng)) * unit();
  const int depths[] = {0, 2, 4, 8};
  in.options.max_subdivision_depth = depths[rng() % 4];
  in.options.max_edge_angle_deg = rng() % 3 == 0 ? 30.0f : 90.0f;
  std::vector<glm::vec3>& n = in.mesh.normals;
  const std::vector<glm::vec3>& p = in.mesh.positions;
  switch (c) {
    case WatertightCase::TangentNormals: {
      const glm::vec3 axis = unit();
      for (size_t v = 0; v < n.size(); ++v) {
        const glm::vec3 t = glm::cross(p[v], axis);
        n[v] = glm::dot(t, t) > 1e-6f ? glm::normalize(t) : p[v];
      }
      break;
    }
    case WatertightCase::RandomNormals:
      for (glm::vec3& x : n) x = unit();
      break;
    case WatertightCase::EyeOnEdgeMidpoint: {
      // (a + b) * 0.5f is the subdivider's own midpoint formula: the midpoint's reflection is undefined.
      const size_t t = rng() % in.mesh.triangle_count(), k = rng() % 3;
      in.eye = (p[in.mesh.indices[3 * t + k]] + p[in.mesh.indices[3 * t + (k + 1) % 3]]) * 0.5f;
      break;
    }
    case WatertightCase::EyeOnVertex: {
      in.eye = p[rng() % p.size()];
      const int axis = static_cast<int>(rng() % 3);
      in.eye[axis] = std::nextafter(in.eye[axis], rng() % 2 ? 10.0f : -10.0f);
      break;
    }
    case WatertightCase::CubeEdgeAndCornerTies: {
      // A cube's vertices on its edges and diagonals have |x| = |y| (= |z|) exactly, and so do their
      // normals (the normalised position); with the eye on a matching diagonal, the eye vector and so
      // the reflection tie exactly too: reflections on cube edges and cube corners.
      in.mesh = make_smooth_cube({.subdivisions = 2 * (level + 1)}).value();
      const float k = 2.0f + 4.0f * u(rng);
      auto sign = [&] { return rng() % 2 ? 1.0f : -1.0f; };
      in.eye = k * glm::vec3(sign(), sign(), rng() % 4 == 0 ? 0.0f : sign());
      break;
    }
  }
  return in;
}

// The stress suite's sequence (uv_generator_stress_test, AdversarialInputsAreWatertight): input
// `run` of the draws from seed kWatertightStressSeed, the kinds in turn, icosphere levels 1 to 3.
inline constexpr unsigned kWatertightStressSeed = 1111;

inline WatertightInput next_stress_watertight_input(std::mt19937& rng, size_t run) {
  const auto kind = static_cast<WatertightCase>(run % kWatertightCaseCount);
  const int level = 1 + static_cast<int>(rng() % 3);
  return make_watertight_input(kind, rng, level);
}

// One input of that sequence on its own, replayed from the seed (a regression case for a run that
// failed). Cheap: drawing an input builds a small icosphere and no buffer.
inline WatertightInput replay_stress_watertight_input(size_t run) {
  std::mt19937 rng(kWatertightStressSeed);
  for (size_t r = 0; r < run; ++r) next_stress_watertight_input(rng, r);
  return next_stress_watertight_input(rng, run);
}

}  // namespace envmap::test
