// DirectionErrorOptions::visible_only: a buffer made without back-face culling, measured over the
// triangles that face the eye, gives the figures of the buffer made with culling (the same
// triangles); with culling it changes nothing; the default still counts every triangle.
#include "geometry/direction_error.h"

#include <optional>

#include <gtest/gtest.h>

#include "geometry/uv_generator.h"
#include "uv_sphere_buffer.h"

namespace envmap {
namespace {

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

UvBuffer sphere_buffer(bool cull) { return test::uv_sphere_buffer(16, kEye, cull); }

DirectionError measure(const UvBuffer& buffer, bool visible_only) {
  DirectionErrorOptions o;
  o.visible_only = visible_only;
  Result<DirectionError> e = measure_direction_error(buffer, kEye, std::nullopt, o);
  EXPECT_TRUE(e.ok()) << (e ? "" : e.error().message);
  return e ? e.value() : DirectionError{};
}

TEST(DirectionErrorVisible, UnculledBufferMeasuresLikeTheCulledOne) {
  const UvBuffer all = sphere_buffer(false), culled = sphere_buffer(true);
  ASSERT_GT(all.stats.triangles_out, culled.stats.triangles_out);
  const DirectionError every = measure(all, false), visible = measure(all, true), reference = measure(culled, false);
  EXPECT_GT(visible.hidden_triangles, 0u);
  EXPECT_EQ(every.hidden_triangles, 0u);
  // The same triangles (clipped alike: the clipper keeps a triangle's winding), so the same figures up
  // to the order of the sums.
  EXPECT_EQ(visible.projective.samples, reference.projective.samples);
  EXPECT_NEAR(visible.projective.mean_texels, reference.projective.mean_texels,
              1e-9 * reference.projective.mean_texels);
  EXPECT_NEAR(visible.affine.mean_texels, reference.affine.mean_texels, 1e-9 * reference.affine.mean_texels);
  EXPECT_DOUBLE_EQ(visible.projective.max_texels, reference.projective.max_texels);
  // Counting the back faces moves the mean: they are not what the eye sees.
  EXPECT_GT(every.projective.samples, visible.projective.samples);
  EXPECT_NE(every.projective.mean_texels, visible.projective.mean_texels);
}

TEST(DirectionErrorVisible, CulledBufferIsUnchanged) {
  const UvBuffer culled = sphere_buffer(true);
  const DirectionError a = measure(culled, false), b = measure(culled, true);
  EXPECT_EQ(b.hidden_triangles, 0u);
  EXPECT_EQ(a.projective.samples, b.projective.samples);
  EXPECT_DOUBLE_EQ(a.projective.mean_texels, b.projective.mean_texels);
  EXPECT_DOUBLE_EQ(a.affine.p95_texels, b.affine.p95_texels);
}

TEST(DirectionErrorVisible, NothingVisibleIsAnError) {
  UvBuffer culled = sphere_buffer(true);
  // From the opposite side every triangle kept for kEye faces away.
  DirectionErrorOptions o;
  o.visible_only = true;
  Result<DirectionError> e = measure_direction_error(culled, -kEye, std::nullopt, o);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("faces the eye"), std::string::npos) << e.error().message;
}

}  // namespace
}  // namespace envmap
