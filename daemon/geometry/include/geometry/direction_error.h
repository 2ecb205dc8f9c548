// Direction error of a UV buffer (docs/DESIGN.md §2, "Errors to measure"): the angle between the
// direction a UV mode samples at a surface point and the direction a per-pixel cube-map lookup would
// use there, in texels of the face resolution (one texel = (pi/2) / face_size radians).
//
// At a point with barycentric weights w over an output triangle's vertices:
//   truth       lookup_direction(sum w*position, normalize(sum w*normal), eye, box)
//   affine      uv interpolated linearly, mapped back to the face's (s, t), face_direction(face, st)
//   projective  uvq interpolated linearly, (u/q, v/q) mapped back to (s, t), face_direction(face, st)
// Both modes are exact at the mesh's own vertices (up to float rounding); between them the error
// falls about 4x per halving of edge length.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/reflection.h"
#include "geometry/uv_buffer.h"

namespace envmap {

// Area-weighted over the sampled surface: every output triangle gets the same number of samples,
// each weighing area / samples in the triangle. `max_texels` is over all samples, so it is a lower
// bound of the true maximum, and a tighter one with random points (DirectionErrorOptions).
// Quantiles come from a histogram with 32 log-spaced bins per octave, so they are within one bin
// (2.2%) of the exact weighted quantile at any buffer size, in constant memory.
struct DirectionErrorStats {
  double mean_texels = 0.0;
  double rms_texels = 0.0;
  double p95_texels = 0.0, p99_texels = 0.0;  // the histogram's quantiles (above)
  double max_texels = 0.0;
  size_t samples = 0;  // samples that entered the statistics
};

struct DirectionError {
  DirectionErrorStats affine;
  DirectionErrorStats projective;
  // The angle between the affine and the projective direction: what the per-pixel divide removes.
  // Both modes share the error of interpolating per-vertex reflections, which dominates on coarse
  // meshes, so this isolates the cost of affine interpolation itself.
  DirectionErrorStats affine_vs_projective;
  // Samples left out because the true direction does not exist there (the eye on the surface).
  size_t skipped_samples = 0;
  // Output triangles left out because they face away from the eye (DirectionErrorOptions::visible_only).
  size_t hidden_triangles = 0;
};

// One texel of a face, in radians: (pi/2) / face_size.
double texel_angle(int face_size);

// The barycentric weights sampled in every output triangle: the centroid, three points towards the
// corners and six near the edges, so that the large errors along clip edges and silhouettes count.
std::span<const glm::dvec3> direction_error_sample_weights();

// The error at one point of output triangle `triangle` (indices[3*triangle ..]), weights summing to
// one. Fails on a malformed triangle (index out of range, vertices on different faces, non-finite
// values) or where the true direction does not exist.
struct PointDirectionError {
  double affine_texels = 0.0;
  double projective_texels = 0.0;
  double affine_vs_projective_texels = 0.0;
};
Result<PointDirectionError> point_direction_error(const UvBuffer& buffer, size_t triangle, const glm::dvec3& weights,
                                                  glm::vec3 eye, const std::optional<BoxProjection>& box);

// Where in each output triangle the error is sampled.
//   Fixed   direction_error_sample_weights(): cheap and the same for every buffer, what the benchmark
//           reports; but ten points never see the worst of a triangle, so its max is optimistic.
//   Random  random_samples points uniform over the triangle's area (barycentrics by the square-root
//           map of two uniforms), from a PCG32 stream seeded per triangle by (seed, triangle index):
//           the same buffer gives the same figures on every run and machine, and a triangle's points
//           do not depend on the others. Points may land next to edges and corners, where the
//           interpolation error peaks.
enum class DirectionErrorPattern { Fixed, Random };

struct DirectionErrorOptions {
  DirectionErrorPattern pattern = DirectionErrorPattern::Fixed;
  int random_samples = 64;  // per triangle, in [1, kMaxRandomDirectionSamples]; Random only
  uint64_t seed = 0x9e3779b97f4a7c15ull;
  // Only output triangles that face `eye` (their geometric normal, from the winding, towards it: the
  // test back-face culling applies to mesh triangles): a buffer made without culling then counts
  // what a viewer sees, as one made with culling does; the others get no samples and no weight.
  bool visible_only = false;
};
inline constexpr int kMaxRandomDirectionSamples = 4096;

// The barycentric weights the Random pattern samples in output triangle `triangle`
// (options.random_samples of them; none when that is out of range).
std::vector<glm::dvec3> direction_error_random_weights(const DirectionErrorOptions& options, size_t triangle);

// Measures the whole buffer. `eye` and `box` must be the ones the buffer was generated with. Fails on
// an empty buffer, an invalid layout, a non-finite eye, a malformed triangle, a buffer whose
// (with visible_only: visible) triangles all have zero area, one where no sample has a true
// direction, or random_samples out of range. Without options: the fixed pattern, every triangle.
Result<DirectionError> measure_direction_error(const UvBuffer& buffer, glm::vec3 eye,
                                               const std::optional<BoxProjection>& box,
                                               const DirectionErrorOptions& options = {});

}  // namespace envmap
