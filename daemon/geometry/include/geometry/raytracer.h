// The ray-traced reference of the test scene (docs/DESIGN.md §1.4, §2 "Errors to measure").
//
// One sample per pixel centre (Camera::ray) by default. A supersampled reference
// (TraceOptions::samples_per_axis = N > 1) averages N x N rays per pixel through the centres of a
// regular grid of sub-pixels, (x + (i + 0.5)/N, y + (j + 0.5)/N) (Camera::ray_through): a one-sample
// reference aliases the walls' checkers and letters seen in the curved mirror, which a rasteriser
// with texture filtering does not, so part of what a GL mode's PSNR measures against it is the
// reference's own aliasing. The colours are averaged in float, [0, 255], before the one rounding to
// 8 bits that the single-sample path does, so N = 1 is that path, bit for bit. The mask keeps its
// meaning at every N: a pixel is on the mirror when its centre ray hits it, not when some sub-pixel
// ray does (silhouette pixels blend mirror and wall; the metrics erode the mask anyway).
//
// A primary ray that hits the mirror is reflected,
// r = d - 2(d.n)n with the exact sphere normal or the mesh's interpolated, normalised vertex normal,
// and the reflected ray is traced to the room's walls from the true hit point (real parallax, not the
// environment-at-infinity of a cube map), with the same bilinear lookup as the GL path. A primary ray
// that misses the mirror shows the wall it reaches. Meshes are traced through a BVH built once per
// RayTracer.
//
// Numerics: everything is finite for every ray: rays parallel to walls or to BVH slabs, grazing hits
// on the sphere (the discriminant is computed in the stable form) and degenerate triangles (skipped).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include <glm/vec3.hpp>

#include "common/cancel.h"
#include "common/result.h"
#include "geometry/image.h"
#include "geometry/scene.h"

namespace envmap {

// 8 x 8 = 64 rays per pixel: enough for the reference to converge well below the GL modes' errors
// (raytracer_supersampling_test), and a bound on the work one option can ask for.
inline constexpr int kMaxSamplesPerAxis = 8;

struct TraceOptions {
  // false: the reflected ray ignores the mirror object, which is what environment mapping can
  // represent. true: it may hit the object again; after max_bounces reflections off the object the last
  // ray looks up the walls ignoring the object.
  bool self_reflection = false;
  int max_bounces = 8;  // >= 1; counts the first reflection
  // false: the reflected ray is traced from its true origin on the mirror to the walls (the
  // reference). true: its direction is looked up from the room's capture centre instead, which is the
  // cube map's own assumption (an environment at infinity): comparing the GL path against this image
  // isolates its interpolation error from the parallax error that only box projection addresses.
  bool distant_environment = false;
  int threads = 0;  // rows are shared among this many threads; 0 = std::thread::hardware_concurrency()
  // Rays per pixel along each axis, N x N in all, in [1, kMaxSamplesPerAxis] (see the top of this file).
  int samples_per_axis = 1;
  // Polled by every thread before each row and every 256 / N^2 pixels within it (well under a
  // millisecond of work); once set, render() returns ErrorKind::Cancelled. Must outlive the call.
  const CancelToken* cancel = nullptr;
};

// Where a ray meets the mirror, and what it sees there.
struct SurfaceSample {
  glm::vec3 point{0.0f};       // world space
  glm::vec3 normal{0.0f};      // unit; the sphere's own, or the mesh's interpolated vertex normal
  glm::vec3 incident{0.0f};    // unit direction of the ray that arrived (eye to point for a pixel)
  glm::vec3 reflection{0.0f};  // unit, r = d - 2(d.n)n
  float distance = 0.0f;       // Euclidean, from the ray origin to point
};

struct ReferenceImage {
  Image image;  // RGBA8, alpha 255
  Mask mask;    // 1 where the pixel's centre ray hit the mirror (at any samples_per_axis)
};

class RayTracer {
 public:
  // Validates the scene (validate_scene) and prepares the mirror (a mesh is moved to world space and
  // put in a BVH). The tracer keeps a reference to `scene`, which must outlive it and stay unchanged.
  static Result<RayTracer> create(const Scene& scene);

  RayTracer(RayTracer&&) noexcept;
  RayTracer& operator=(RayTracer&&) noexcept;
  ~RayTracer();

  // The reference picture for a pose. Fails on an invalid pose, an eye outside the room or, for the
  // sphere, inside the mirror, or invalid options (max_bounces < 1, threads < 0, samples_per_axis
  // outside [1, kMaxSamplesPerAxis]); with kind
  // Cancelled once options.cancel is set.
  Result<ReferenceImage> render(const Pose& pose, const TraceOptions& options = {}) const;

  // The first hit of the ray from origin along dir on the mirror further than t_min (a Euclidean
  // distance) from the origin. dir must be finite and non-zero (asserted); it need not be unit length.
  // Mesh triangles are hit from either side.
  std::optional<SurfaceSample> intersect_mirror(glm::vec3 origin, glm::vec3 dir, float t_min = 0.0f) const;

  // The hit point, normal and reflection direction of pixel (x, y), or nothing where the pixel's
  // primary ray misses the mirror. The GL comparisons and the direction-error metric use this.
  std::optional<SurfaceSample> sample_pixel(const Camera& camera, int x, int y) const;

  // The colour the pixel's centre ray shows (components in [0, 255]), and whether it is on the
  // mirror. One sample: options.samples_per_axis is render()'s alone.
  glm::vec4 shade_pixel(const Camera& camera, int x, int y, const TraceOptions& options,
                        bool* on_mirror = nullptr) const;

  // The colour one ray from the eye shows, and whether it meets the mirror.
  glm::vec4 shade_ray(const Ray& ray, const TraceOptions& options, bool* on_mirror = nullptr) const;

  const Scene& scene() const { return *scene_; }

 private:
  struct MeshBvh;
  RayTracer(const Scene& scene, std::unique_ptr<MeshBvh> bvh);

  // The mean colour of pixel (x, y)'s n x n sub-pixel rays; on_mirror from its centre ray.
  glm::vec4 shade_supersampled(const Camera& camera, int x, int y, int n, const TraceOptions& options,
                               bool& on_mirror) const;

  const Scene* scene_;
  std::unique_ptr<MeshBvh> bvh_;  // null for the analytic sphere
  float offset_ = 0.0f;           // self-intersection offset of secondary rays, scaled to the object
};

// create + render in one call, for a single picture.
Result<ReferenceImage> trace_reference(const Scene& scene, const Pose& pose, const TraceOptions& options = {});

// What render(pose, options) costs, in ray-triangle units, from the counts alone (constant time), so
// a caller can bound the work before it starts:
//   pixels * N^2 * (1 + bounces) * (1 for the analytic sphere, floor(log2(triangles)) + 1 for a mesh)
// with bounces = 1 (the reflected ray), or max_bounces with self_reflection, and N = samples_per_axis
// (clamped to [1, kMaxSamplesPerAxis]; render() refuses the others). An even N also shoots each
// pixel's centre ray for the mask: one primary-ray test more, at most an eighth of the rest, within
// the slack below and not counted. One unit is about one
// ray-primitive test: a BVH ray visits about log2(triangles) levels. It is the work a pixel may take
// (every ray hitting the mirror, every bounce used), not a measured time: misses cost less, and a
// ray that grazes many boxes of a badly shaped mesh more. 0 for an empty or invalid pose size;
// saturates at UINT64_MAX.
uint64_t estimate_trace_work(const Scene& scene, const Pose& pose, const TraceOptions& options = {});

}  // namespace envmap
