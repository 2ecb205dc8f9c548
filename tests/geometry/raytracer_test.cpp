// The ray-traced reference: geometry of the analytic sphere, the mask, numerics, and the mesh path
// (BVH) against the analytic sphere.
#include "geometry/raytracer.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/image_metrics.h"
#include "geometry/mesh_builtin.h"

namespace envmap {
namespace {

bool finite3(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

bool same_rgb(const Image& a, const Image& b, int x, int y) {
  return std::equal(a.pixel(x, y), a.pixel(x, y) + 3, b.pixel(x, y));
}

// The default scene with smaller walls: the geometry is what these tests look at.
Scene small_scene() { return make_default_scene(128); }

TEST(RayTracerTest, CentrePixelReflectsBackTowardsTheEye) {
  const Scene scene = small_scene();
  Pose pose;
  pose.width = pose.height = 257;  // odd: pixel (128, 128) lies on the optical axis
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok()) << tracer.error().message;
  const Result<Camera> camera = Camera::from_pose(pose);
  ASSERT_TRUE(camera.ok());

  const std::optional<SurfaceSample> s = tracer->sample_pixel(camera.value(), 128, 128);
  ASSERT_TRUE(s.has_value());
  const glm::vec3 to_eye = glm::normalize(pose.eye);  // the sphere is at the origin
  EXPECT_NEAR(glm::length(s->point - to_eye), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::dot(s->normal, to_eye), 1.0f, 1e-6f);
  EXPECT_NEAR(glm::dot(s->reflection, to_eye), 1.0f, 1e-6f);
  EXPECT_NEAR(s->distance, glm::length(pose.eye) - 1.0f, 1e-5f);

  // So the pixel shows the wall behind the camera: +Z, for an eye at z = 3.2 looking down -z.
  const WallHit behind = intersect_room(scene.room, s->point, s->reflection);
  EXPECT_EQ(behind.wall, CubeFace::PosZ);
  const Result<ReferenceImage> ref = tracer->render(pose);
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  Image expected(1, 1);
  put_pixel(expected, 0, 0, sample_wall(scene, behind));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(ref->image.pixel(128, 128)[c], expected.rgba[static_cast<size_t>(c)], 1) << c;
  EXPECT_EQ(ref->image.pixel(128, 128)[3], 255);
  EXPECT_EQ(ref->mask.at(128, 128), 1);
}

TEST(RayTracerTest, SilhouetteRadiusMatchesTheProjection) {
  const Scene scene = small_scene();
  const Pose pose;  // 512 x 512, looking at the sphere centre: the silhouette is a circle
  const Result<ReferenceImage> ref = trace_reference(scene, pose);
  ASSERT_TRUE(ref.ok()) << ref.error().message;

  const double d = glm::length(glm::dvec3(pose.eye));
  const double half_fov = 0.5 * static_cast<double>(pose.vfov_deg) * std::numbers::pi / 180.0;
  const double focal = 0.5 * pose.height / std::tan(half_fov);
  const double radius_px = focal * std::tan(std::asin(1.0 / d));

  const double from_area = std::sqrt(static_cast<double>(ref->mask.count()) / std::numbers::pi);
  EXPECT_NEAR(from_area, radius_px, 1.0);

  // Along the middle row, the mask's extent is the diameter.
  int first = -1, last = -1;
  for (int x = 0; x < pose.width; ++x)
    if (ref->mask.at(x, pose.height / 2) != 0) {
      if (first < 0) first = x;
      last = x;
    }
  ASSERT_GE(first, 0);
  EXPECT_NEAR(0.5 * (last - first + 1), radius_px, 1.0);
  EXPECT_NEAR(0.5 * (first + last + 1), 0.5 * pose.width, 1.0);  // centred
}

TEST(RayTracerTest, MaskIsExactlyTheRaysThatMeetTheSphere) {
  const Scene scene = small_scene();
  Pose pose;
  pose.width = 300;
  pose.height = 200;
  pose.target = glm::vec3(0.4f, -0.2f, 0.0f);  // sphere off the axis: an ellipse, not a circle
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  const Result<ReferenceImage> ref = tracer->render(pose);
  ASSERT_TRUE(ref.ok());
  const Result<Camera> camera = Camera::from_pose(pose);
  ASSERT_TRUE(camera.ok());
  int checked = 0;
  for (int y = 0; y < pose.height; ++y)
    for (int x = 0; x < pose.width; ++x) {
      const Ray ray = camera->ray(x, y);
      // Distance of the sphere centre from the ray, in double.
      const glm::dvec3 o(ray.origin), d = glm::normalize(glm::dvec3(ray.direction));
      const double miss = glm::length(-o - glm::dot(-o, d) * d);
      if (std::abs(miss - 1.0) < 1e-5) continue;  // on the silhouette to float precision
      ++checked;
      ASSERT_EQ(ref->mask.at(x, y), miss < 1.0 ? 1 : 0) << x << "," << y << " miss distance " << miss;
    }
  EXPECT_GT(checked, pose.width * pose.height - 50);
}

TEST(RayTracerTest, BackgroundPixelsShowTheWalls) {
  const Scene scene = small_scene();
  Pose pose;
  pose.width = pose.height = 64;
  const Result<ReferenceImage> ref = trace_reference(scene, pose);
  ASSERT_TRUE(ref.ok());
  const Result<Camera> camera = Camera::from_pose(pose);
  ASSERT_TRUE(camera.ok());
  Image expected(1, 1);
  const Ray ray = camera->ray(0, 0);  // a corner: far from the sphere
  ASSERT_EQ(ref->mask.at(0, 0), 0);
  put_pixel(expected, 0, 0, trace_walls(scene, ray.origin, ray.direction));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(ref->image.pixel(0, 0)[c], expected.rgba[static_cast<size_t>(c)]);
}

TEST(RayTracerTest, GrazingAndAxisParallelRaysStayFinite) {
  const Scene scene = small_scene();
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  // Exactly tangent: hits at the touching point with the ray's own direction as the reflection.
  const std::optional<SurfaceSample> tangent = tracer->intersect_mirror({-3.0f, 1.0f, 0.0f}, {2.0f, 0.0f, 0.0f});
  ASSERT_TRUE(tangent.has_value());
  EXPECT_NEAR(tangent->distance, 3.0f, 1e-3f);
  EXPECT_TRUE(finite3(tangent->reflection));
  EXPECT_NEAR(glm::dot(tangent->reflection, glm::vec3(1.0f, 0.0f, 0.0f)), 1.0f, 1e-5f);
  EXPECT_FALSE(tracer->intersect_mirror({-3.0f, 1.0001f, 0.0f}, {1.0f, 0.0f, 0.0f}).has_value());
  EXPECT_FALSE(tracer->intersect_mirror({-3.0f, 0.0f, 0.0f}, {-1.0f, 0.0f, 0.0f}).has_value());  // behind

  // Eyes on the axes, looking along axes: rays parallel to walls and slabs everywhere.
  const glm::vec3 eyes[] = {{0.0f, 0.0f, 3.0f}, {0.0f, 4.0f, 0.0f}, {-4.9f, 0.0f, 0.0f}, {2.0f, 2.0f, 2.0f}};
  for (const glm::vec3& eye : eyes) {
    Pose pose;
    pose.eye = eye;
    const bool on_y_axis = eye.x == 0.0f && eye.z == 0.0f;
    pose.up = on_y_axis ? glm::vec3(0.0f, 0.0f, -1.0f) : glm::vec3(0.0f, 1.0f, 0.0f);
    pose.width = pose.height = 65;
    pose.vfov_deg = 120.0f;
    const Result<Camera> camera = Camera::from_pose(pose);
    ASSERT_TRUE(camera.ok()) << camera.error().message;
    for (int y = 0; y < pose.height; ++y)
      for (int x = 0; x < pose.width; ++x) {
        bool on = false;
        const glm::vec4 c = tracer->shade_pixel(camera.value(), x, y, TraceOptions{}, &on);
        ASSERT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b) && std::isfinite(c.a));
        if (const std::optional<SurfaceSample> s = tracer->sample_pixel(camera.value(), x, y)) {
          ASSERT_TRUE(on);
          ASSERT_TRUE(finite3(s->point) && finite3(s->normal) && finite3(s->reflection));
          ASSERT_NEAR(glm::length(s->reflection), 1.0f, 1e-5f);
        }
      }
  }
}

TEST(RayTracerTest, RefusesBadPosesAndOptions) {
  const Scene scene = small_scene();
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  Pose outside;
  outside.eye = glm::vec3(0.0f, 0.0f, 7.0f);
  EXPECT_FALSE(tracer->render(outside).ok());
  Pose in_sphere;
  in_sphere.eye = glm::vec3(0.0f, 0.0f, 0.5f);
  EXPECT_FALSE(tracer->render(in_sphere).ok());
  Pose bad;
  bad.vfov_deg = 0.0f;
  EXPECT_FALSE(tracer->render(bad).ok());
  TraceOptions options;
  options.max_bounces = 0;
  EXPECT_FALSE(tracer->render(Pose{}, options).ok());

  Scene broken = small_scene();
  broken.mirror = MirrorSphere{glm::vec3(0.0f), -1.0f};
  EXPECT_FALSE(RayTracer::create(broken).ok());
}

TEST(RayTracerTest, ThreadCountDoesNotChangeThePicture) {
  const Scene scene = small_scene();
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  Pose pose;
  pose.width = 96;
  pose.height = 80;
  TraceOptions one, three;
  one.threads = 1;
  three.threads = 3;
  const Result<ReferenceImage> a = tracer->render(pose, one), b = tracer->render(pose, three);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->image.rgba, b->image.rgba);
  EXPECT_EQ(a->mask.bits, b->mask.bits);
}

TEST(RayTracerTest, SelfReflectionChangesNothingOnAConvexSphere) {
  const Scene scene = small_scene();
  Pose pose;
  pose.width = pose.height = 128;
  TraceOptions self;
  self.self_reflection = true;
  const Result<ReferenceImage> a = trace_reference(scene, pose), b = trace_reference(scene, pose, self);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->image.rgba, b->image.rgba);
}

TEST(RayTracerTest, DistantEnvironmentLooksUpTheCubeFaces) {
  const Scene scene = small_scene();
  const std::array<Image, 6> faces = render_cube_faces(scene, 128);
  Pose pose;
  pose.width = pose.height = 160;
  TraceOptions distant;
  distant.distant_environment = true;
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  const Result<ReferenceImage> parallax = tracer->render(pose), infinite = tracer->render(pose, distant);
  ASSERT_TRUE(parallax.ok() && infinite.ok());
  EXPECT_EQ(parallax->mask.bits, infinite->mask.bits);
  const Result<Camera> camera = Camera::from_pose(pose);
  ASSERT_TRUE(camera.ok());
  size_t on_mirror = 0, differ = 0;
  for (int y = 0; y < pose.height; ++y)
    for (int x = 0; x < pose.width; ++x) {
      const std::optional<SurfaceSample> s = tracer->sample_pixel(camera.value(), x, y);
      if (!s) {
        // The background is the same either way.
        ASSERT_TRUE(same_rgb(parallax->image, infinite->image, x, y));
        continue;
      }
      ++on_mirror;
      // What a cube map does: the face the reflection falls on, at its (s, t).
      const CubeFace f = select_face(s->reflection);
      const glm::vec2 st = face_st(f, s->reflection);
      Image expected(1, 1);
      put_pixel(expected, 0, 0, sample_bilinear(faces[static_cast<size_t>(face_index(f))], st.x, st.y));
      for (size_t c = 0; c < 3; ++c) ASSERT_NEAR(infinite->image.pixel(x, y)[c], expected.rgba[c], 1) << x << "," << y;
      if (!same_rgb(parallax->image, infinite->image, x, y)) ++differ;
    }
  // A unit sphere in a room of half-size 5: parallax moves most of the reflection.
  EXPECT_GT(differ, on_mirror / 2);
}

// Two spheres side by side in one mesh: with self-reflection each shows the other.
Mesh two_spheres(int rings) {
  const Result<Mesh> one = make_uv_sphere({.rings = rings, .segments = 2 * rings, .radius = 0.7f});
  EXPECT_TRUE(one.ok());
  Mesh mesh;
  for (float dx : {-0.8f, 0.8f}) {
    const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
    for (size_t i = 0; i < one->positions.size(); ++i) {
      mesh.positions.push_back(one->positions[i] + glm::vec3(dx, 0.0f, 0.0f));
      mesh.normals.push_back(one->normals[i]);
    }
    for (uint32_t index : one->indices) mesh.indices.push_back(base + index);
  }
  return mesh;
}

TEST(RayTracerTest, SelfReflectionShowsTheObjectInItself) {
  Scene scene = small_scene();
  scene.mirror = MirrorMesh{two_spheres(24), ObjectTransform{}};
  Pose pose;
  pose.width = pose.height = 128;
  TraceOptions self;
  self.self_reflection = true;
  const Result<ReferenceImage> a = trace_reference(scene, pose), b = trace_reference(scene, pose, self);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->mask.bits, b->mask.bits);
  size_t differ = 0;
  for (int y = 0; y < pose.height; ++y)
    for (int x = 0; x < pose.width; ++x) {
      if (!same_rgb(a->image, b->image, x, y)) {
        ++differ;
        EXPECT_EQ(a->mask.at(x, y), 1) << "background changed at " << x << "," << y;
      }
    }
  EXPECT_GT(differ, 100u);  // the inner sides of both spheres
}

Scene mesh_sphere_scene(size_t triangles, const glm::mat4& model = glm::mat4(1.0f)) {
  Scene scene = make_default_scene(256);
  const Result<Mesh> mesh = make_uv_sphere_with_triangles(triangles);
  EXPECT_TRUE(mesh.ok());
  const Result<ObjectTransform> transform = ObjectTransform::from_model(model);
  EXPECT_TRUE(transform.ok());
  scene.mirror = MirrorMesh{mesh.value(), transform.value()};
  return scene;
}

TEST(RayTracerTest, MeshSphereConvergesToTheAnalyticSphere) {
  Scene analytic = make_default_scene(256);
  Pose pose;
  pose.width = pose.height = 256;
  const Result<ReferenceImage> ref = trace_reference(analytic, pose);
  ASSERT_TRUE(ref.ok());
  double previous = 0.0;
  for (size_t triangles : {500u, 5000u, 50000u}) {
    const Scene scene = mesh_sphere_scene(triangles);
    const Result<ReferenceImage> mesh = trace_reference(scene, pose);
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    const Result<ImageError> e = compare_to_reference(mesh->image, ref->image, ref->mask);
    ASSERT_TRUE(e.ok()) << e.error().message;
    EXPECT_GT(e->psnr_db, previous + 3.0) << triangles << " triangles";
    previous = e->psnr_db;
    // An inscribed polyhedron: never larger than the sphere, and only a little smaller.
    for (size_t i = 0; i < mesh->mask.bits.size(); ++i)
      ASSERT_LE(mesh->mask.bits[i], ref->mask.bits[i]) << "pixel " << i << ", " << triangles << " triangles";
    EXPECT_GT(static_cast<double>(mesh->mask.count()), 0.97 * static_cast<double>(ref->mask.count()));
  }
  EXPECT_GT(previous, 35.0);
}

TEST(RayTracerTest, MeshHasNoCracksBetweenTriangles) {
  // Every ray well inside the polyhedron's silhouette must hit some triangle: edge and vertex hits
  // must not slip through. 20k triangles: ~100 segments, the polyhedron is within R*cos(pi/100).
  const Scene scene = mesh_sphere_scene(20000);
  const Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  for (const glm::vec3 eye : {glm::vec3(0.0f, 0.0f, 3.0f), glm::vec3(0.6f, 1.2f, 3.2f), glm::vec3(0.0f, 3.0f, 0.01f)}) {
    Pose pose;
    pose.eye = eye;
    pose.width = pose.height = 201;
    const Result<Camera> camera = Camera::from_pose(pose);
    ASSERT_TRUE(camera.ok());
    for (int y = 0; y < pose.height; ++y)
      for (int x = 0; x < pose.width; ++x) {
        const Ray ray = camera->ray(x, y);
        const glm::vec3 closest = ray.origin - glm::dot(ray.origin, ray.direction) * ray.direction;
        if (glm::length(closest) > 0.99f) continue;
        const std::optional<SurfaceSample> s = tracer->sample_pixel(camera.value(), x, y);
        ASSERT_TRUE(s.has_value()) << "crack at " << x << "," << y;
        ASSERT_TRUE(finite3(s->normal) && finite3(s->reflection));
        ASSERT_NEAR(glm::length(s->normal), 1.0f, 1e-5f);
        // Interpolated normals of a fine sphere are within a degree of the true ones.
        ASSERT_GT(glm::dot(s->normal, glm::normalize(s->point)), 0.9998f);
      }
  }
}

TEST(RayTracerTest, MeshTransformPlacesTheObject) {
  // A unit sphere mesh scaled by 0.5 and moved to (1, 0.5, 0) covers what the analytic sphere does.
  const glm::mat4 model = glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(1.0f, 0.5f, 0.0f)), glm::vec3(0.5f));
  const Scene mesh_scene = mesh_sphere_scene(40000, model);
  Scene analytic = make_default_scene(256);
  analytic.mirror = MirrorSphere{glm::vec3(1.0f, 0.5f, 0.0f), 0.5f};
  Pose pose;
  pose.width = pose.height = 200;
  const Result<ReferenceImage> a = trace_reference(analytic, pose), m = trace_reference(mesh_scene, pose);
  ASSERT_TRUE(a.ok() && m.ok());
  const double ratio = static_cast<double>(m->mask.count()) / static_cast<double>(a->mask.count());
  EXPECT_GT(ratio, 0.98);
  EXPECT_LE(ratio, 1.0);
  const Result<ImageError> e = compare_to_reference(m->image, a->image, a->mask);
  ASSERT_TRUE(e.ok());
  EXPECT_GT(e->psnr_db, 30.0);
}

}  // namespace
}  // namespace envmap
