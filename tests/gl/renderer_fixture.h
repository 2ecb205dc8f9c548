// The fixture of the renderer suites parameterised by backend (kTestBackends): a renderer on the
// test's backend given a scene's environment and mirror, which is how each of them starts. Where the
// machine has no such renderer the test is skipped with the reason (no GL is not a failure of the
// code under test).
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <memory>

#include "geometry/scene.h"
#include "gl/renderer.h"

namespace envmap::gl::testing {

// Gives `renderer` the scene's mirror as a mesh of about `triangles` triangles.
inline ::testing::AssertionResult set_scene_mirror(Renderer& renderer, const Scene& scene, size_t triangles) {
  Result<MirrorGeometry> mirror = mirror_geometry(scene.mirror, triangles);
  if (!mirror) return ::testing::AssertionFailure() << "mirror geometry: " << mirror.error().message;
  if (Status s = renderer.set_mirror(mirror->mesh, mirror->transform); !s)
    return ::testing::AssertionFailure() << "set_mirror: " << s.error().message;
  return ::testing::AssertionSuccess();
}

class RendererFixture : public ::testing::TestWithParam<const char*> {
 protected:
  // Makes renderer_ on the parameter's backend with `options` (whose backend it sets), or skips the
  // test; then gives it the scene's cube faces rendered at `face_size` texels, its room, and its
  // mirror in about `mirror_triangles` triangles. Called last in SetUp: a skip or a failure here ends
  // SetUp and the test with it.
  void set_up_renderer(const Scene& scene, int face_size, size_t mirror_triangles, RendererOptions options = {}) {
    options.context.backend = GetParam();
    Result<std::unique_ptr<Renderer>> r = Renderer::create(options);
    if (!r) GTEST_SKIP() << "no GL renderer on " << GetParam() << ": " << r.error().message;
    renderer_ = std::move(r.value());
    ASSERT_TRUE(renderer_->set_environment({render_cube_faces(scene, face_size), scene.room}).ok());
    ASSERT_TRUE(set_scene_mirror(*renderer_, scene, mirror_triangles));
  }

  std::unique_ptr<Renderer> renderer_;
};

}  // namespace envmap::gl::testing
