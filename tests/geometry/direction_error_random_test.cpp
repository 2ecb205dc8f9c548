// The direction error's random pattern (DirectionErrorOptions): reproducible points uniform over each
// triangle, statistics that are exactly those of its points, a tighter max than the fixed pattern's,
// the fixed pattern still the default, and sample counts out of range refused.
#include "geometry/direction_error.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/uv_generator.h"
#include "uv_checks.h"
#include "uv_sphere_buffer.h"

namespace envmap {
namespace {

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

UvBuffer sphere_buffer(int rings) { return test::uv_sphere_buffer(rings, kEye, /*cull_backfaces=*/true); }

DirectionErrorOptions random_points(int n, uint64_t seed = DirectionErrorOptions{}.seed) {
  DirectionErrorOptions o;
  o.pattern = DirectionErrorPattern::Random;
  o.random_samples = n;
  o.seed = seed;
  return o;
}

DirectionError measure(const UvBuffer& buffer, const DirectionErrorOptions& options) {
  Result<DirectionError> e = measure_direction_error(buffer, kEye, std::nullopt, options);
  EXPECT_TRUE(e.ok()) << (e ? "" : e.error().message);
  return e ? e.value() : DirectionError{};
}

TEST(DirectionErrorRandom, PointsAreReproducibleInsideAndUniform) {
  const DirectionErrorOptions o = random_points(4000);
  const std::vector<glm::dvec3> a = direction_error_random_weights(o, 7), b = direction_error_random_weights(o, 7);
  ASSERT_EQ(a.size(), 4000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, direction_error_random_weights(o, 8));                       // another triangle, other points
  EXPECT_NE(a, direction_error_random_weights(random_points(4000, 1), 7));  // another seed
  glm::dvec3 mean(0.0);
  size_t near_edge = 0;
  for (const glm::dvec3& w : a) {
    EXPECT_NEAR(w.x + w.y + w.z, 1.0, 1e-15);
    EXPECT_GE(std::min({w.x, w.y, w.z}), 0.0);
    mean += w / static_cast<double>(a.size());
    near_edge += std::min({w.x, w.y, w.z}) < 0.05 ? 1 : 0;
  }
  // Uniform over the area: the mean is the centroid, and a strip 0.05 wide along the three edges
  // holds 1 - (1 - 3 * 0.05)^2 = 27.75% of the area, points the fixed pattern never visits.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(mean[i], 1.0 / 3.0, 0.01);
  EXPECT_NEAR(static_cast<double>(near_edge) / static_cast<double>(a.size()), 0.2775, 0.03);
  // The same points on every machine: PCG32 and the square-root map, no <random> distribution.
  const glm::dvec3 first = direction_error_random_weights(random_points(1, 42), 0).front();
  EXPECT_NEAR(first.x + first.y + first.z, 1.0, 1e-15);
  EXPECT_TRUE(direction_error_random_weights(random_points(0), 0).empty());
}

// A golden value from outside the code: PCG32 seeded (42, 54), as pcg-c-basic's pcg32_srandom_r
// seeds it, starts 0xa15c02b7 0x7b47f409 0xba1d3330 0x83d2f293 (the reference demo's output); the
// square-root map of (u + 0.5) / 2^32 gives these weights (computed from those four numbers alone).
TEST(DirectionErrorRandom, TheSamplerIsReferencePcg32) {
  const std::vector<glm::dvec3> w = direction_error_random_weights(random_points(2, 42), 54);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_DOUBLE_EQ(w[0].x, 0.20607921016800257);
  EXPECT_DOUBLE_EQ(w[0].y, 0.4115949990125031);
  EXPECT_DOUBLE_EQ(w[0].z, 0.3823257908194943);
  EXPECT_DOUBLE_EQ(w[1].x, 0.14735232597984393);
  EXPECT_DOUBLE_EQ(w[1].y, 0.41358736602122026);
  EXPECT_DOUBLE_EQ(w[1].z, 0.4390603079989358);
}

// Mean and max exactly those of the triangles' own random points, each weighing area / points.
TEST(DirectionErrorRandom, StatisticsAreThoseOfItsPoints) {
  const UvBuffer buffer = sphere_buffer(12);
  const DirectionErrorOptions o = random_points(16);
  const DirectionError e = measure(buffer, o);
  double sum_w = 0.0, sum_we = 0.0, max = 0.0;
  size_t samples = 0;
  for (size_t t = 0; t < buffer.indices.size() / 3; ++t) {
    const double area = test::triangle_area(glm::dvec3(buffer.vertices[buffer.indices[3 * t]].position),
                                            glm::dvec3(buffer.vertices[buffer.indices[3 * t + 1]].position),
                                            glm::dvec3(buffer.vertices[buffer.indices[3 * t + 2]].position));
    for (const glm::dvec3& w : direction_error_random_weights(o, t)) {
      const Result<PointDirectionError> p = point_direction_error(buffer, t, w, kEye, std::nullopt);
      ASSERT_TRUE(p.ok()) << p.error().message;
      sum_w += area / 16.0;
      sum_we += area / 16.0 * p->projective_texels;
      max = std::max(max, p->projective_texels);
      ++samples;
    }
  }
  EXPECT_EQ(e.projective.samples, samples);
  EXPECT_EQ(samples, buffer.indices.size() / 3 * 16);
  EXPECT_NEAR(e.projective.mean_texels, sum_we / sum_w, 1e-9 * e.projective.mean_texels);
  EXPECT_DOUBLE_EQ(e.projective.max_texels, max);
  EXPECT_LE(e.projective.p99_texels, e.projective.max_texels);
  // And reproducible: the same figures on a second run.
  EXPECT_DOUBLE_EQ(measure(buffer, o).projective.p99_texels, e.projective.p99_texels);
}

// Ten fixed points per triangle see about the same mean as random ones, and their max is a lower
// bound that enough random points pass (64 may not: the fixed edge points sit where the error is large).
TEST(DirectionErrorRandom, AgreesOnTheMeanAndFindsALargerMax) {
  const UvBuffer buffer = sphere_buffer(16);
  const DirectionError fixed = measure(buffer, {});
  const DirectionError random = measure(buffer, random_points(64));
  const DirectionError many = measure(buffer, random_points(1024));
  RecordProperty("fixed_max",
                 std::to_string(fixed.affine.max_texels) + " " + std::to_string(fixed.projective.max_texels));
  RecordProperty("random64_max",
                 std::to_string(random.affine.max_texels) + " " + std::to_string(random.projective.max_texels));
  RecordProperty("random1024_max",
                 std::to_string(many.affine.max_texels) + " " + std::to_string(many.projective.max_texels));
  EXPECT_GT(many.affine.max_texels, fixed.affine.max_texels);
  EXPECT_GT(many.projective.max_texels, fixed.projective.max_texels);
  const Result<DirectionError> plain = measure_direction_error(buffer, kEye, std::nullopt);  // the fixed default
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->projective.mean_texels, fixed.projective.mean_texels);
  EXPECT_EQ(plain->projective.samples, fixed.projective.samples);
  for (auto [f, r] : {std::pair{fixed.affine, random.affine}, std::pair{fixed.projective, random.projective}}) {
    EXPECT_NEAR(r.mean_texels / f.mean_texels, 1.0, 0.15);
    EXPECT_GT(r.max_texels, 0.9 * f.max_texels);
  }
  EXPECT_EQ(random.projective.samples + random.skipped_samples, buffer.indices.size() / 3 * 64);
}

TEST(DirectionErrorRandom, SampleCountsOutOfRangeAreRefused) {
  const UvBuffer buffer = sphere_buffer(8);
  for (int n : {0, -3, kMaxRandomDirectionSamples + 1}) {
    const Result<DirectionError> e = measure_direction_error(buffer, kEye, std::nullopt, random_points(n));
    ASSERT_FALSE(e.ok()) << n;
    EXPECT_NE(e.error().message.find("random_samples must be in [1, 4096], got " + std::to_string(n)),
              std::string::npos)
        << e.error().message;
  }
  // The fixed pattern ignores the count.
  DirectionErrorOptions fixed;
  fixed.random_samples = 0;
  EXPECT_TRUE(measure_direction_error(buffer, kEye, std::nullopt, fixed).ok());
}

}  // namespace
}  // namespace envmap
