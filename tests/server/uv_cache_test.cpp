#include "server/uv_cache.h"

#include <cstring>

#include <gtest/gtest.h>

#include "geometry/mesh_builtin.h"

namespace envmap::server {
namespace {

TEST(UvCacheKey, DependsOnEyeTransformSceneAndOptionsOnly) {
  const ObjectTransform identity;
  const ObjectTransform moved =
      ObjectTransform::from_model(glm::mat4(1.0f) + glm::mat4(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0)).value();
  UvOptions options;
  const UvCacheKey base = UvCacheKey::make(1, identity, {0, 0, 3}, options);
  EXPECT_EQ(base, UvCacheKey::make(1, identity, {0, 0, 3}, options));
  EXPECT_FALSE(base == UvCacheKey::make(2, identity, {0, 0, 3}, options));
  EXPECT_FALSE(base == UvCacheKey::make(1, moved, {0, 0, 3}, options));
  EXPECT_FALSE(base == UvCacheKey::make(1, identity, {0, 0.001f, 3}, options));
  UvOptions culled = options;
  culled.cull_backfaces = true;
  EXPECT_FALSE(base == UvCacheKey::make(1, identity, {0, 0, 3}, culled));
  UvOptions boxed = options;
  boxed.box_projection = BoxProjection{};
  EXPECT_FALSE(base == UvCacheKey::make(1, identity, {0, 0, 3}, boxed));
  UvOptions gutter = options;
  gutter.layout.gutter = 3;
  EXPECT_FALSE(base == UvCacheKey::make(1, identity, {0, 0, 3}, gutter));
}

// Byte for byte: UvVertex is a packed wire layout (48 bytes, no padding), so memcmp is exact.
bool same_buffer(const UvBuffer& a, const UvBuffer& b) {
  return a.indices == b.indices && a.vertices.size() == b.vertices.size() &&
         std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(UvVertex)) == 0;
}

// get_uvs carries an eye and no view direction, so every request from one eye (a client turning its
// view on the spot) maps to one key: it is generated once and served from the cache afterwards, and
// what the cache returns is the generator's buffer for that eye, not merely one of the same size.
TEST(UvCache, TheSameEyeHitsAndReturnsTheGeneratorsBuffer) {
  const Mesh mesh = make_uv_sphere({.rings = 8, .segments = 16}).value();
  const ObjectTransform transform;
  UvGenerator generator;
  UvCache cache(4);
  UvOptions options;
  options.layout.face_size = 64;
  const glm::vec3 eye(0.5f, 1.0f, 3.0f), other_eye(-2.0f, 0.5f, 1.0f);
  int generated = 0;
  glm::vec3 generating_for = eye;
  auto generate = [&](UvBuffer& out) {
    ++generated;
    return generator.generate(mesh, transform, generating_for, options, out);
  };
  const UvCacheKey key = UvCacheKey::make(7, transform, eye, options);
  Result<const UvBuffer*> first = cache.get_or_generate(key, generate);
  ASSERT_TRUE(first) << first.error().message;
  Result<const UvBuffer*> second = cache.get_or_generate(UvCacheKey::make(7, transform, eye, options), generate);
  ASSERT_TRUE(second);
  EXPECT_EQ(generated, 1);
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(cache.misses(), 1u);
  EXPECT_EQ(second.value(), first.value()) << "a hit hands out the cached buffer itself";
  UvBuffer fresh;
  ASSERT_TRUE(generator.generate(mesh, transform, eye, options, fresh));
  EXPECT_TRUE(same_buffer(*second.value(), fresh));

  // Another eye misses, and gets its own buffer, which differs from the first.
  generating_for = other_eye;
  Result<const UvBuffer*> third = cache.get_or_generate(UvCacheKey::make(7, transform, other_eye, options), generate);
  ASSERT_TRUE(third);
  EXPECT_EQ(generated, 2);
  EXPECT_EQ(cache.misses(), 2u);
  EXPECT_FALSE(same_buffer(*third.value(), fresh));
}

TEST(UvCache, EvictsTheLeastRecentlyUsedAndForgetsFailures) {
  UvCache cache(2);
  const ObjectTransform t;
  const UvOptions o;
  auto key = [&](float x) { return UvCacheKey::make(1, t, {x, 0, 3}, o); };
  auto fill = [](UvBuffer& b) {
    b.indices = {0, 1, 2};
    return ok_status();
  };
  ASSERT_TRUE(cache.get_or_generate(key(1), fill));
  ASSERT_TRUE(cache.get_or_generate(key(2), fill));
  ASSERT_TRUE(cache.get_or_generate(key(1), fill));  // 1 is now the most recent
  ASSERT_TRUE(cache.get_or_generate(key(3), fill));  // evicts 2
  EXPECT_NE(cache.find(key(1)), nullptr);
  EXPECT_EQ(cache.find(key(2)), nullptr);
  Result<const UvBuffer*> failed =
      cache.get_or_generate(key(4), [](UvBuffer&) { return Status(Error{"eye on a vertex"}); });
  EXPECT_FALSE(failed);
  EXPECT_EQ(cache.find(key(4)), nullptr);
  cache.clear();
  EXPECT_EQ(cache.size(), 0u);
}

}  // namespace
}  // namespace envmap::server
