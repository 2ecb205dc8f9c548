// The direction error metric: exact where the answer is known (mesh vertices, an independent
// re-derivation of both modes), the O(h^2) convergence docs/DESIGN.md §2 predicts, projective below
// affine, honest quantiles, and failures on buffers it cannot measure.
#include "geometry/direction_error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "geometry/cube_face.h"
#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"
#include "uv_checks.h"

namespace envmap {
namespace {

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

UvBuffer generate(const Mesh& mesh, const UvOptions& options, glm::vec3 eye = kEye) {
  UvGenerator generator;
  UvBuffer buffer;
  const Status s = generator.generate(mesh, ObjectTransform(), eye, options, buffer);
  EXPECT_TRUE(s.ok()) << (s ? "" : s.error().message);
  EXPECT_EQ(test::buffer_problem(buffer), "");
  return buffer;
}

UvBuffer sphere_buffer(int rings, bool cull = true) {
  UvOptions options;
  options.cull_backfaces = cull;
  return generate(make_uv_sphere({.rings = rings, .segments = 2 * rings}).value(), options);
}

DirectionError measure(const UvBuffer& buffer, const std::optional<BoxProjection>& box = std::nullopt,
                       glm::vec3 eye = kEye) {
  Result<DirectionError> e = measure_direction_error(buffer, eye, box);
  EXPECT_TRUE(e.ok()) << (e ? "" : e.error().message);
  return e ? e.value() : DirectionError{};
}

bool all_finite(const DirectionErrorStats& s) {
  return std::isfinite(s.mean_texels) && std::isfinite(s.rms_texels) && std::isfinite(s.p95_texels) &&
         std::isfinite(s.p99_texels) && std::isfinite(s.max_texels);
}

// Whether an output vertex is one of the mesh's own vertices (identity transform): there both modes
// store the exact lookup direction. Clip points and subdivision midpoints are not.
class MeshVertexSet {
 public:
  explicit MeshVertexSet(const Mesh& mesh) {
    for (const glm::vec3& p : mesh.positions) keys_.push_back({p.x, p.y, p.z});
    std::sort(keys_.begin(), keys_.end());
  }
  bool contains(const glm::vec3& p) const { return std::binary_search(keys_.begin(), keys_.end(), Key{p.x, p.y, p.z}); }

 private:
  using Key = std::array<float, 3>;
  std::vector<Key> keys_;
};

TEST(DirectionError, TexelIsAQuarterTurnOverTheFaceSize) {
  EXPECT_DOUBLE_EQ(texel_angle(512), std::numbers::pi / 1024.0);
  EXPECT_DOUBLE_EQ(texel_angle(1), std::numbers::pi / 2.0);
}

TEST(DirectionError, SampleWeightsAreInteriorBarycentricPoints) {
  const std::span<const glm::dvec3> weights = direction_error_sample_weights();
  ASSERT_GE(weights.size(), 7u);
  EXPECT_NEAR(weights[0].x, 1.0 / 3.0, 1e-15);  // the centroid
  for (const glm::dvec3& w : weights) {
    EXPECT_NEAR(w.x + w.y + w.z, 1.0, 1e-15);
    EXPECT_GT(std::min({w.x, w.y, w.z}), 0.0);
  }
}

TEST(DirectionError, EmptyOrMalformedBufferIsAnError) {
  EXPECT_FALSE(measure_direction_error(UvBuffer{}, kEye, std::nullopt).ok());

  UvBuffer bad_index = sphere_buffer(4);
  bad_index.indices[1] = static_cast<uint32_t>(bad_index.vertices.size());
  const Result<DirectionError> e1 = measure_direction_error(bad_index, kEye, std::nullopt);
  ASSERT_FALSE(e1.ok());
  EXPECT_NE(e1.error().message.find("out of range"), std::string::npos) << e1.error().message;

  UvBuffer mixed = sphere_buffer(4);
  mixed.vertices[mixed.indices[0]].face = (mixed.vertices[mixed.indices[1]].face + 1) % 6;
  const Result<DirectionError> e2 = measure_direction_error(mixed, kEye, std::nullopt);
  ASSERT_FALSE(e2.ok());
  EXPECT_NE(e2.error().message.find("different faces"), std::string::npos) << e2.error().message;

  EXPECT_FALSE(measure_direction_error(sphere_buffer(4), glm::vec3(NAN), std::nullopt).ok());
}

TEST(DirectionError, ZeroAtMeshVerticesAndBothModesAgreeAtEveryVertex) {
  const Mesh mesh = make_uv_sphere({.rings = 16, .segments = 32}).value();
  UvOptions options;
  const UvBuffer buffer = generate(mesh, options);
  const MeshVertexSet mesh_vertices(mesh);
  const std::array<glm::dvec3, 3> corners = {glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1)};
  size_t mesh_corners = 0;
  for (size_t t = 0; t < buffer.indices.size() / 3; ++t)
    for (size_t k = 0; k < 3; ++k) {
      const Result<PointDirectionError> e = point_direction_error(buffer, t, corners[k], kEye, std::nullopt);
      ASSERT_TRUE(e.ok()) << e.error().message;
      // uv is stored in float: about 1e-4 texels of rounding at face size 512.
      EXPECT_LT(e->affine_vs_projective_texels, 2e-3) << "triangle " << t;
      if (mesh_vertices.contains(buffer.vertices[buffer.indices[3 * t + k]].position)) {
        ++mesh_corners;
        EXPECT_LT(e->affine_texels, 2e-3) << "triangle " << t;
        EXPECT_LT(e->projective_texels, 2e-3) << "triangle " << t;
      }
    }
  EXPECT_GT(mesh_corners, buffer.indices.size() / 2);
  // ... and not zero in between, or the test above would prove nothing.
  const DirectionError e = measure(buffer);
  EXPECT_GT(e.affine.mean_texels, 0.1);
  EXPECT_GT(e.projective.mean_texels, 0.1);
}

// Re-derives both sampled directions from the per-vertex lookup directions, the way a GPU would see
// them, for every output triangle made of three mesh vertices.
TEST(DirectionError, MatchesAnIndependentDerivationOfBothModes) {
  const Mesh mesh = make_uv_sphere({.rings = 8, .segments = 16}).value();
  const UvBuffer buffer = generate(mesh, UvOptions{});
  const MeshVertexSet mesh_vertices(mesh);
  const glm::dvec3 eye(kEye);
  const double texel = texel_angle(buffer.layout.face_size);
  auto angle = [](const glm::dvec3& a, const glm::dvec3& b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
  };
  size_t checked = 0;
  for (size_t t = 0; t < buffer.indices.size() / 3; ++t) {
    std::array<const UvVertex*, 3> v{};
    bool all_mesh = true;
    for (size_t k = 0; k < 3; ++k) {
      v[k] = &buffer.vertices[buffer.indices[3 * t + k]];
      all_mesh = all_mesh && mesh_vertices.contains(v[k]->position);
    }
    if (!all_mesh) continue;
    const CubeFace face = static_cast<CubeFace>(v[0]->face);
    std::array<glm::dvec3, 3> r;
    for (size_t k = 0; k < 3; ++k)
      ASSERT_TRUE(lookup_direction(glm::dvec3(v[k]->position), glm::dvec3(v[k]->normal), eye, nullptr, r[k]));
    for (const glm::dvec3& w : direction_error_sample_weights()) {
      const glm::dvec3 x =
          w.x * glm::dvec3(v[0]->position) + w.y * glm::dvec3(v[1]->position) + w.z * glm::dvec3(v[2]->position);
      const glm::dvec3 n = glm::normalize(w.x * glm::dvec3(v[0]->normal) + w.y * glm::dvec3(v[1]->normal) +
                                          w.z * glm::dvec3(v[2]->normal));
      glm::dvec3 truth;
      ASSERT_TRUE(lookup_direction(x, n, eye, nullptr, truth));
      // Projective: the central projection of the interpolated reflection vectors.
      const glm::dvec3 projective = w.x * r[0] + w.y * r[1] + w.z * r[2];
      // Affine: (s, t) interpolated linearly on the face.
      const glm::dvec2 st = w.x * face_st(face, r[0]) + w.y * face_st(face, r[1]) + w.z * face_st(face, r[2]);
      const glm::dvec3 affine = face_direction(face, st);

      const Result<PointDirectionError> e = point_direction_error(buffer, t, w, kEye, std::nullopt);
      ASSERT_TRUE(e.ok()) << e.error().message;
      EXPECT_NEAR(e->projective_texels, angle(projective, truth) / texel, 2e-3) << "triangle " << t;
      EXPECT_NEAR(e->affine_texels, angle(affine, truth) / texel, 2e-3) << "triangle " << t;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100u);
}

// On a coarse sphere most of the error is the interpolation of per-vertex reflections, which both
// modes share, so projective wins by a modest factor there (about 1.3x at 8 rings) and by about 2x
// once triangles are small (32 rings and up), where the affine mode's own distortion dominates.
TEST(DirectionError, ProjectiveIsBelowAffine) {
  for (int rings : {8, 16, 32, 64}) {
    const DirectionError e = measure(sphere_buffer(rings));
    SCOPED_TRACE(rings);
    EXPECT_LT(e.projective.mean_texels, e.affine.mean_texels);
    EXPECT_LT(e.projective.rms_texels, e.affine.rms_texels);
    EXPECT_LT(e.projective.p95_texels, e.affine.p95_texels);
    EXPECT_LE(e.projective.max_texels, e.affine.max_texels * 1.05);
    const double ratio = e.affine.mean_texels / e.projective.mean_texels;
    EXPECT_GT(ratio, rings == 8 ? 1.15 : (rings == 16 ? 1.4 : 1.6));
  }
}

// Halving the edge length (twice the rings and segments) should divide the error by about 4.
TEST(DirectionError, FallsAboutFourfoldPerHalvingOfEdgeLength) {
  std::vector<DirectionError> levels;
  for (int rings : {16, 32, 64}) levels.push_back(measure(sphere_buffer(rings)));
  for (size_t i = 0; i + 1 < levels.size(); ++i) {
    SCOPED_TRACE(i);
    const DirectionError& coarse = levels[i];
    const DirectionError& fine = levels[i + 1];
    for (auto [c, f] : {std::pair{coarse.affine, fine.affine}, std::pair{coarse.projective, fine.projective}}) {
      EXPECT_GE(c.mean_texels / f.mean_texels, 2.5);
      EXPECT_LE(c.mean_texels / f.mean_texels, 6.0);
      EXPECT_GE(c.rms_texels / f.rms_texels, 2.5);
      EXPECT_LE(c.rms_texels / f.rms_texels, 6.0);
      EXPECT_GE(c.p95_texels / f.p95_texels, 2.5);
      EXPECT_LE(c.p95_texels / f.p95_texels, 6.0);
    }
  }
}

// Mean and max exactly, quantiles to the histogram's resolution, against a sorted weighted list.
TEST(DirectionError, StatisticsMatchAnExactWeightedComputation) {
  const UvBuffer buffer = sphere_buffer(16);
  const DirectionError e = measure(buffer);
  struct Sample {
    double texels, weight;
  };
  std::vector<Sample> samples;
  const std::span<const glm::dvec3> weights = direction_error_sample_weights();
  for (size_t t = 0; t < buffer.indices.size() / 3; ++t) {
    const double area = test::triangle_area(glm::dvec3(buffer.vertices[buffer.indices[3 * t]].position),
                                            glm::dvec3(buffer.vertices[buffer.indices[3 * t + 1]].position),
                                            glm::dvec3(buffer.vertices[buffer.indices[3 * t + 2]].position));
    for (const glm::dvec3& w : weights) {
      const Result<PointDirectionError> p = point_direction_error(buffer, t, w, kEye, std::nullopt);
      ASSERT_TRUE(p.ok());
      samples.push_back({p->affine_texels, area / static_cast<double>(weights.size())});
    }
  }
  ASSERT_EQ(e.affine.samples, samples.size());
  EXPECT_EQ(e.skipped_samples, 0u);
  double sum_w = 0.0, sum_we = 0.0, sum_we2 = 0.0, max = 0.0;
  for (const Sample& s : samples) {
    sum_w += s.weight;
    sum_we += s.weight * s.texels;
    sum_we2 += s.weight * s.texels * s.texels;
    max = std::max(max, s.texels);
  }
  EXPECT_NEAR(e.affine.mean_texels, sum_we / sum_w, 1e-9 * e.affine.mean_texels);
  EXPECT_NEAR(e.affine.rms_texels, std::sqrt(sum_we2 / sum_w), 1e-9 * e.affine.rms_texels);
  EXPECT_DOUBLE_EQ(e.affine.max_texels, max);
  std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.texels < b.texels; });
  auto exact_quantile = [&](double q) {
    double below = 0.0;
    for (const Sample& s : samples) {
      below += s.weight;
      if (below >= q * sum_w) return s.texels;
    }
    return samples.back().texels;
  };
  EXPECT_NEAR(e.affine.p95_texels, exact_quantile(0.95), 0.025 * exact_quantile(0.95));
  EXPECT_NEAR(e.affine.p99_texels, exact_quantile(0.99), 0.025 * exact_quantile(0.99));
  EXPECT_LE(e.affine.mean_texels, e.affine.rms_texels);
  EXPECT_LE(e.affine.p95_texels, e.affine.p99_texels);
  EXPECT_LE(e.affine.p99_texels, e.affine.max_texels);
}

// The box must be the one the buffer was made with: measuring against plain reflections instead
// shows the whole parallax correction as error.
TEST(DirectionError, UsesTheBoxProjectionItIsGiven) {
  UvOptions options;
  options.cull_backfaces = true;
  options.box_projection = BoxProjection{glm::vec3(-4.0f), glm::vec3(4.0f), glm::vec3(0.5f, 0.2f, -0.3f)};
  const UvBuffer buffer = generate(make_uv_sphere({.rings = 32, .segments = 64}).value(), options);
  const DirectionError right = measure(buffer, options.box_projection);
  const DirectionError wrong = measure(buffer, std::nullopt);
  EXPECT_LT(right.projective.mean_texels, 2.0);
  EXPECT_GT(wrong.projective.mean_texels, 10.0 * right.projective.mean_texels);
}

// Hard cases stay finite: a smooth cube whose reflections sweep fast, never subdivided (so wide
// triangles are snapped to one face), with box projection, and an eye close to the surface.
TEST(DirectionError, NaNFreeOnHardCases) {
  UvOptions options;
  options.max_subdivision_depth = 0;
  options.box_projection = BoxProjection{glm::vec3(-3.0f), glm::vec3(3.0f), glm::vec3(0.1f, -0.2f, 0.3f)};
  const Mesh cube = make_smooth_cube({.subdivisions = 2}).value();
  for (glm::vec3 eye : {kEye, glm::vec3(0.1f, 0.2f, 1.05f)}) {
    const UvBuffer buffer = generate(cube, options, eye);
    ASSERT_GT(buffer.stats.depth_limited, 0u);
    const DirectionError e = measure(buffer, options.box_projection, eye);
    EXPECT_TRUE(all_finite(e.affine));
    EXPECT_TRUE(all_finite(e.projective));
    EXPECT_TRUE(all_finite(e.affine_vs_projective));
    const size_t expected_samples = buffer.stats.triangles_out * direction_error_sample_weights().size();
    EXPECT_EQ(e.affine.samples + e.skipped_samples, expected_samples);
    EXPECT_LE(e.affine.max_texels, std::numbers::pi / texel_angle(buffer.layout.face_size));
  }
}

TEST(DirectionError, ScalesWithTheFaceSize) {
  const Mesh mesh = make_uv_sphere({.rings = 16, .segments = 32}).value();
  UvOptions small, large;
  small.layout.face_size = 128;
  large.layout.face_size = 1024;
  const DirectionError es = measure(generate(mesh, small));
  const DirectionError el = measure(generate(mesh, large));
  // The same angles, counted in texels eight times as small.
  EXPECT_NEAR(el.projective.mean_texels / es.projective.mean_texels, 8.0, 0.01);
  EXPECT_NEAR(el.affine.mean_texels / es.affine.mean_texels, 8.0, 0.01);
}

}  // namespace
}  // namespace envmap
