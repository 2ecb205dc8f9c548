// The supersampled reference (TraceOptions::samples_per_axis): one sample is today's picture to the
// bit, N x N samples blend the silhouette and converge, the mask keeps its centre-ray meaning, the
// work estimate grows by N^2, and N outside [1, 8] is refused.
#include "geometry/raytracer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/image_metrics.h"
#include "geometry/mesh_builtin.h"

namespace envmap {
namespace {

Scene small_scene() { return make_default_scene(128); }

Scene mesh_scene() {
  Scene scene = small_scene();
  scene.mirror = MirrorMesh{make_uv_sphere_with_triangles(4000).value(), ObjectTransform{}};
  return scene;
}

Pose small_pose() {
  Pose pose;
  pose.width = 96;
  pose.height = 80;
  return pose;
}

ReferenceImage render(const RayTracer& tracer, const Pose& pose, int samples, bool distant = false) {
  TraceOptions options;
  options.samples_per_axis = samples;
  options.distant_environment = distant;
  Result<ReferenceImage> ref = tracer.render(pose, options);
  EXPECT_TRUE(ref.ok()) << ref.error().message;
  return ref.ok() ? std::move(ref.value()) : ReferenceImage{};
}

// Used by the x86-64 golden hashes below only; maybe_unused keeps other architectures' -Werror
// builds (unused-function) from failing on it.
[[maybe_unused]] uint64_t fnv1a(const std::vector<uint8_t>& bytes) {
  uint64_t h = 1469598103934665603ull;
  for (uint8_t b : bytes) {
    h ^= b;
    h *= 1099511628211ull;
  }
  return h;
}

TEST(RayTracerSupersampling, OneSampleIsTheSingleSamplePathToTheBit) {
  for (const Scene& scene : {small_scene(), mesh_scene()}) {
    const Result<RayTracer> tracer = RayTracer::create(scene);
    ASSERT_TRUE(tracer.ok()) << tracer.error().message;
    const Pose pose = small_pose();
    const ReferenceImage ref = render(tracer.value(), pose, 1);
    const Camera camera = Camera::from_pose(pose).value();
    Image expected(pose.width, pose.height);
    for (int y = 0; y < pose.height; ++y)
      for (int x = 0; x < pose.width; ++x) {
        bool on_mirror = false;
        const glm::vec4 c = tracer->shade_pixel(camera, x, y, {}, &on_mirror);
        put_pixel(expected, x, y, glm::vec4(c.r, c.g, c.b, 255.0f));
        ASSERT_EQ(ref.mask.at(x, y), on_mirror ? 1 : 0) << x << "," << y;
      }
    EXPECT_EQ(ref.image.rgba, expected.rgba);
    // Camera::ray is ray_through the pixel centre, to the bit.
    const Ray a = camera.ray(17, 33), b = camera.ray_through(17.5f, 33.5f);
    EXPECT_EQ(a.direction, b.direction);
  }
#if defined(__x86_64__)
  // The pictures the tracer made before supersampling existed (hashes of the RGBA bytes and the mask
  // taken on the commit before it). x86-64 only: GCC contracts a*b+c into fused multiply-adds on
  // aarch64, which moves a few values by one (docs/testing.md, the arm64 cross test).
  const Scene sphere_scene = small_scene(), mesh_s = mesh_scene();  // the tracers keep references
  const Result<RayTracer> sphere = RayTracer::create(sphere_scene);
  const Result<RayTracer> mesh = RayTracer::create(mesh_s);
  ASSERT_TRUE(sphere.ok() && mesh.ok());
  const ReferenceImage s = render(sphere.value(), small_pose(), 1);
  EXPECT_EQ(fnv1a(s.image.rgba), 0xd55db16b84ba5729ull);
  EXPECT_EQ(fnv1a(s.mask.bits), 0xaac081f1bc5f51fbull);
  EXPECT_EQ(fnv1a(render(sphere.value(), small_pose(), 1, true).image.rgba), 0xfbefd127c8e067b7ull);
  EXPECT_EQ(fnv1a(render(mesh.value(), small_pose(), 1).image.rgba), 0xce63dfa928444588ull);
#endif
}

TEST(RayTracerSupersampling, TheMaskIsTheCentreRaysAtEveryN) {
  const Scene scene = small_scene();
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  const Mask one = render(tracer.value(), small_pose(), 1).mask;
  for (int n : {2, 3, 4, 5}) EXPECT_EQ(render(tracer.value(), small_pose(), n).mask.bits, one.bits) << "N = " << n;
}

// Pixels where the centre-ray mask changes within the 3x3 neighbourhood (the silhouette), and pixels
// at least `margin` pixels inside the mask (the interior).
struct Regions {
  Mask silhouette, interior;
};

Regions regions(const Mask& mask, int margin) {
  Regions r{Mask(mask.width, mask.height), mask};
  for (int i = 0; i < margin; ++i) r.interior = erode_mask(r.interior);
  for (int y = 1; y + 1 < mask.height; ++y)
    for (int x = 1; x + 1 < mask.width; ++x) {
      bool any = false, all = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          any = any || mask.at(x + dx, y + dy) != 0;
          all = all && mask.at(x + dx, y + dy) != 0;
        }
      r.silhouette.at(x, y) = any && !all ? 1 : 0;
    }
  return r;
}

TEST(RayTracerSupersampling, SilhouettePixelsBlendAndTheInteriorBarelyMoves) {
  const Scene scene = small_scene();
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  Pose pose;
  pose.width = pose.height = 256;
  const ReferenceImage one = render(tracer.value(), pose, 1), four = render(tracer.value(), pose, 4);
  const Regions reg = regions(one.mask, 3);
  ASSERT_GT(reg.silhouette.count(), 100u);
  ASSERT_GT(reg.interior.count(), 1000u);

  // A silhouette pixel's four-by-four mean lies between what its neighbours' centres see (mirror on
  // one side, wall on the other), give or take the texture's variation inside the pixel.
  constexpr int kSlack = 12;
  size_t silhouette = 0, bracketed = 0, changed = 0;
  for (int y = 0; y < pose.height; ++y)
    for (int x = 0; x < pose.width; ++x) {
      if (reg.silhouette.at(x, y) == 0) continue;
      ++silhouette;
      bool inside = true;
      int diff = 0;
      for (int c = 0; c < 3; ++c) {
        int lo = 255, hi = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            lo = std::min<int>(lo, one.image.pixel(x + dx, y + dy)[c]);
            hi = std::max<int>(hi, one.image.pixel(x + dx, y + dy)[c]);
          }
        const int v = four.image.pixel(x, y)[c];
        inside = inside && v >= lo - kSlack && v <= hi + kSlack;
        diff = std::max(diff, std::abs(v - one.image.pixel(x, y)[c]));
      }
      bracketed += inside ? 1 : 0;
      changed += diff > 8 ? 1 : 0;
    }
  EXPECT_GE(bracketed, silhouette * 95 / 100) << bracketed << " of " << silhouette;
  EXPECT_GE(changed, silhouette / 3) << changed << " of " << silhouette;  // edge pixels are blended

  // Inside, only the texture's own detail (the checkers' and letters' edges seen in the mirror) is
  // filtered: most interior pixels barely move, unlike the edge ones.
  std::vector<int> interior_diffs, silhouette_diffs;
  for (int y = 0; y < pose.height; ++y)
    for (int x = 0; x < pose.width; ++x) {
      int diff = 0;
      for (int c = 0; c < 3; ++c) diff = std::max(diff, std::abs(four.image.pixel(x, y)[c] - one.image.pixel(x, y)[c]));
      if (reg.interior.at(x, y) != 0) interior_diffs.push_back(diff);
      if (reg.silhouette.at(x, y) != 0) silhouette_diffs.push_back(diff);
    }
  auto quantile = [](std::vector<int> v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
  };
  const int interior_median = quantile(interior_diffs, 0.5), silhouette_median = quantile(silhouette_diffs, 0.5);
  RecordProperty("interior_median", interior_median);
  RecordProperty("silhouette_median", silhouette_median);
  EXPECT_LE(interior_median, 4) << "silhouette median " << silhouette_median;
  EXPECT_GE(silhouette_median, 4 * std::max(interior_median, 1)) << "interior median " << interior_median;
  const Result<ImageError> interior = compare_images(four.image, one.image, reg.interior);
  ASSERT_TRUE(interior.ok());
  EXPECT_GT(interior->psnr_db, 25.0);
}

TEST(RayTracerSupersampling, MoreSamplesConverge) {
  for (const Scene& scene : {small_scene(), mesh_scene()}) {
    const Result<RayTracer> tracer = RayTracer::create(scene);
    ASSERT_TRUE(tracer.ok());
    const Pose pose = small_pose();
    const ReferenceImage eight = render(tracer.value(), pose, 8);
    const Mask everything = [&] {
      Mask m(pose.width, pose.height);
      std::fill(m.bits.begin(), m.bits.end(), uint8_t{1});
      return m;
    }();
    double previous = 0.0;
    for (int n : {1, 2, 4}) {
      const ReferenceImage r = render(tracer.value(), pose, n);
      const Result<ImageError> object = compare_to_reference(r.image, eight.image, eight.mask);
      const Result<ImageError> whole = compare_images(r.image, eight.image, everything);
      ASSERT_TRUE(object.ok() && whole.ok());
      EXPECT_GT(whole->psnr_db, previous) << "N = " << n;
      if (n > 1) {
        EXPECT_GT(whole->psnr_db, previous + 2.0) << "N = " << n;
      }
      previous = whole->psnr_db;
      if (n == 4) {
        EXPECT_GT(object->psnr_db, 35.0);
      }
    }
    // The same ordering over the object alone (the metrics' eroded mask).
    const double psnr2 = compare_to_reference(render(tracer.value(), pose, 2).image, eight.image, eight.mask)->psnr_db;
    const double psnr4 = compare_to_reference(render(tracer.value(), pose, 4).image, eight.image, eight.mask)->psnr_db;
    EXPECT_LT(psnr2, psnr4);
  }
}

TEST(RayTracerSupersampling, ThreadCountDoesNotChangeTheSupersampledPicture) {
  const Scene scene = mesh_scene();
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  TraceOptions one, three;
  one.samples_per_axis = three.samples_per_axis = 3;
  one.threads = 1;
  three.threads = 3;
  const Result<ReferenceImage> a = tracer->render(small_pose(), one), b = tracer->render(small_pose(), three);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->image.rgba, b->image.rgba);
}

TEST(RayTracerSupersampling, SamplesOutsideOneToEightAreRefused) {
  const Scene scene = small_scene();
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  for (int n : {0, -1, 9, 1000}) {
    TraceOptions options;
    options.samples_per_axis = n;
    const Result<ReferenceImage> r = tracer->render(small_pose(), options);
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_NE(r.error().message.find("samples_per_axis must be in [1, 8], got " + std::to_string(n)), std::string::npos)
        << r.error().message;
  }
}

TEST(RayTracerSupersampling, TheWorkEstimateGrowsByNSquared) {
  const Scene sphere = small_scene(), mesh = mesh_scene();
  Pose pose;
  pose.width = 640;
  pose.height = 480;
  TraceOptions bounces;
  bounces.self_reflection = true;
  for (const Scene* scene : {&sphere, &mesh})
    for (TraceOptions options : {TraceOptions{}, bounces}) {
      const uint64_t one = estimate_trace_work(*scene, pose, options);
      for (uint64_t n = 1; n <= 8; ++n) {
        options.samples_per_axis = static_cast<int>(n);
        EXPECT_EQ(estimate_trace_work(*scene, pose, options), one * n * n) << n;
      }
      options.samples_per_axis = 0;  // render() refuses it; the estimate counts it as 1
      EXPECT_EQ(estimate_trace_work(*scene, pose, options), one);
      options.samples_per_axis = 100;
      EXPECT_EQ(estimate_trace_work(*scene, pose, options), one * 64);
    }
  // Saturation still holds with the extra factor.
  pose.width = pose.height = 16384;
  bounces.max_bounces = 2147483647;
  bounces.samples_per_axis = 8;
  EXPECT_EQ(estimate_trace_work(mesh, pose, bounces), UINT64_MAX);
}

}  // namespace
}  // namespace envmap
