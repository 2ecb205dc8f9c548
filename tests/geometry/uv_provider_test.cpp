#include "geometry/uv_provider.h"

#include <cstring>
#include <thread>

#include <gtest/gtest.h>

#include "geometry/mesh_builtin.h"

namespace envmap {
namespace {

TEST(UvKey, DependsOnEyeTransformMirrorAndOptionsButNotViewCulling) {
  const ObjectTransform identity;
  const ObjectTransform moved =
      ObjectTransform::from_model(glm::mat4(1.0f) + glm::mat4(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0)).value();
  UvOptions options;
  const UvKey base = UvKey::make(1, identity, {0, 0, 3}, options);
  EXPECT_EQ(base, UvKey::make(1, identity, {0, 0, 3}, options));
  EXPECT_FALSE(base == UvKey::make(2, identity, {0, 0, 3}, options));
  EXPECT_FALSE(base == UvKey::make(1, moved, {0, 0, 3}, options));
  EXPECT_FALSE(base == UvKey::make(1, identity, {0, 0.001f, 3}, options));
  UvOptions culled = options;
  culled.cull_backfaces = true;
  EXPECT_FALSE(base == UvKey::make(1, identity, {0, 0, 3}, culled));
  UvOptions boxed = options;
  boxed.box_projection = BoxProjection{};
  EXPECT_FALSE(base == UvKey::make(1, identity, {0, 0, 3}, boxed));
  UvOptions gutter = options;
  gutter.layout.gutter = 3;
  EXPECT_FALSE(base == UvKey::make(1, identity, {0, 0, 3}, gutter));
  UvOptions refined = options;
  refined.max_direction_error = 0.5f;
  EXPECT_FALSE(base == UvKey::make(1, identity, {0, 0, 3}, refined));
  // The pyramid an entry is culled to is the entry's, compared by containment, not by key.
  UvOptions viewed = options;
  viewed.view_culling = ViewPyramid{};
  EXPECT_EQ(base, UvKey::make(1, identity, {0, 0, 3}, viewed));
}

// Byte for byte: UvVertex is a packed wire layout (48 bytes, no padding), so memcmp is exact.
bool same_buffer(const UvBuffer& a, const UvBuffer& b) {
  return a.indices == b.indices && a.vertices.size() == b.vertices.size() &&
         std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(UvVertex)) == 0;
}

struct Sphere {
  Mesh mesh = make_uv_sphere({.rings = 8, .segments = 16}).value();
  ObjectTransform transform;
  UvOptions options = [] {
    UvOptions o;
    o.layout.face_size = 64;
    return o;
  }();
  UvRequest request(glm::vec3 eye, uint64_t mirror = 7) const {
    return UvRequest{.mesh = mesh,
                     .mirror_id = mirror,
                     .transform = transform,
                     .eye = eye,
                     .options = options,
                     .view = std::nullopt};
  }
};

// get_uvs carries an eye and no view direction, so every request from one eye (a client turning its
// view on the spot) has one key: generated once, served from the cache afterwards, and what the
// cache serves is the generator's buffer for that eye, not merely one of the same size.
TEST(UvProvider, TheSameEyeHitsAndServesTheGeneratorsBuffer) {
  const Sphere s;
  UvProvider provider(1, 4);
  const glm::vec3 eye(0.5f, 1.0f, 3.0f), other_eye(-2.0f, 0.5f, 1.0f);
  Result<UvProvider::Provided> first = provider.provide(s.request(eye));
  ASSERT_TRUE(first) << first.error().message;
  EXPECT_FALSE(first->reused);
  Result<UvProvider::Provided> second = provider.provide(s.request(eye));
  ASSERT_TRUE(second);
  EXPECT_TRUE(second->reused);
  EXPECT_EQ(second->generate_ms, 0.0);
  EXPECT_EQ(provider.generations(), 1u);
  EXPECT_EQ(provider.hits(), 1u);
  EXPECT_EQ(&second->lease.buffer(), &first->lease.buffer()) << "a hit hands out the cached buffer itself";
  EXPECT_EQ(second->lease.serial(), first->lease.serial());
  UvGenerator generator;
  UvBuffer fresh;
  ASSERT_TRUE(generator.generate(s.mesh, s.transform, eye, s.options, fresh));
  EXPECT_TRUE(same_buffer(second->lease.buffer(), fresh));

  // Another eye misses and gets its own buffer; so does another mirror at the same eye.
  Result<UvProvider::Provided> third = provider.provide(s.request(other_eye));
  ASSERT_TRUE(third);
  EXPECT_FALSE(third->reused);
  EXPECT_NE(third->lease.serial(), first->lease.serial());
  EXPECT_FALSE(same_buffer(third->lease.buffer(), fresh));
  ASSERT_TRUE(provider.provide(s.request(eye, 8)));
  EXPECT_EQ(provider.generations(), 3u);
}

// A render's buffer is culled to its view widened by a margin: views inside that pyramid are served
// from it, a view that leaves it (or a request that wants every view) is not.
TEST(UvProvider, ACulledBufferServesOnlyViewsInsideItsPyramid) {
  const Sphere s;
  UvProvider provider(1, 4);
  Pose pose;
  pose.eye = {0.0f, 0.0f, 4.0f};
  pose.target = {0.0f, 0.0f, 0.0f};
  UvRequest culled = s.request(pose.eye);
  culled.options.view_culling = view_pyramid(pose, 10.0f);
  culled.view = view_pyramid(pose, 0.0f);
  ASSERT_TRUE(provider.provide(culled));

  Pose turned = pose;
  turned.target = {0.3f, 0.0f, 0.0f};  // about 4 degrees
  UvRequest small_turn = culled;
  small_turn.view = view_pyramid(turned, 0.0f);
  EXPECT_TRUE(provider.find(small_turn));

  Pose away = pose;
  away.target = {3.0f, 0.0f, 0.0f};  // about 37 degrees
  UvRequest big_turn = culled;
  big_turn.view = view_pyramid(away, 0.0f);
  EXPECT_FALSE(provider.find(big_turn));
  EXPECT_FALSE(provider.find(s.request(pose.eye))) << "an unculled request is never served a culled buffer";

  // An unculled buffer serves every view with its key.
  ASSERT_TRUE(provider.provide(s.request(pose.eye)));
  EXPECT_TRUE(provider.find(big_turn));
}

TEST(UvProvider, EvictsTheLeastRecentlyUsedAndForgetsFailures) {
  const Sphere s;
  UvProvider provider(1, 2);
  auto eye = [](float x) { return glm::vec3(x, 0.5f, 3.0f); };
  ASSERT_TRUE(provider.provide(s.request(eye(1))));
  ASSERT_TRUE(provider.provide(s.request(eye(2))));
  ASSERT_TRUE(provider.provide(s.request(eye(1))));  // 1 is now the most recent
  ASSERT_TRUE(provider.provide(s.request(eye(3))));  // evicts 2
  EXPECT_TRUE(provider.find(s.request(eye(1))));
  EXPECT_FALSE(provider.find(s.request(eye(2))));
  UvRequest limited = s.request(eye(4));
  limited.limits.max_indices = 3;
  Result<UvProvider::Provided> failed = provider.provide(limited);
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().kind, ErrorKind::LimitExceeded);
  EXPECT_FALSE(provider.find(s.request(eye(4))));
  EXPECT_TRUE(provider.find(s.request(eye(3)))) << "a failed generation evicts nothing";
  EXPECT_TRUE(provider.find(s.request(eye(1))));
  EXPECT_EQ(provider.generations(), 3u) << "only a generation that succeeded counts";
  provider.clear();
  EXPECT_EQ(provider.size(), 0u);
}

// A lease keeps its buffer's bits while it is held, even after the entry is evicted and the cache
// makes other buffers; storage nobody holds is reused rather than allocated again.
TEST(UvProvider, ALeasedBufferOutlivesItsEntryAndFreeStorageIsReused) {
  const Sphere s;
  UvProvider provider(1, 1);
  Result<UvProvider::Provided> held = provider.provide(s.request({0.5f, 1.0f, 3.0f}));
  ASSERT_TRUE(held);
  UvBuffer copy = held->lease.buffer();
  const UvBuffer* held_storage = &held->lease.buffer();
  Result<UvProvider::Provided> next = provider.provide(s.request({-2.0f, 0.5f, 1.0f}));
  ASSERT_TRUE(next);
  EXPECT_NE(&next->lease.buffer(), held_storage) << "a held buffer is never written";
  EXPECT_TRUE(same_buffer(held->lease.buffer(), copy));

  // Once let go, the evicted buffer's storage serves the next one instead of a new allocation.
  held->lease.reset();
  Result<UvProvider::Provided> third = provider.provide(s.request({1.0f, -1.0f, 2.5f}));
  ASSERT_TRUE(third);
  EXPECT_EQ(&third->lease.buffer(), held_storage) << "storage nobody holds serves the next buffer";
  // Held on another thread and let go there: the next buffer reuses it after the hand-back.
  std::thread holder([lease = std::move(third->lease)]() mutable { lease.reset(); });
  holder.join();
  ASSERT_TRUE(provider.provide(s.request({2.0f, 1.0f, 2.0f})));
}

// A new mirror: release_memory gives back the cache's storage and the generator's scratch, both
// sized for the last mesh, and the next mirror's buffers are what a fresh provider makes.
TEST(UvProvider, ReleaseMemoryGivesBackWhatTheLastMirrorGrew) {
  const Mesh large = make_uv_sphere({.rings = 96, .segments = 192}).value();
  // Moved, so the generator keeps its per-vertex world positions too.
  const ObjectTransform moved =
      ObjectTransform::from_model(glm::mat4(1.0f) + glm::mat4(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0)).value();
  const Sphere small;
  UvProvider provider(1, 2);
  const glm::vec3 eye(0.5f, 1.0f, 5.0f);
  ASSERT_TRUE(provider.provide(UvRequest{
      .mesh = large, .mirror_id = 1, .transform = moved, .eye = eye, .options = small.options, .view = std::nullopt}));
  const uint64_t large_bytes = provider.memory_bytes() + provider.scratch_bytes();
  ASSERT_GT(provider.memory_bytes(), 0u);
  ASSERT_GT(provider.scratch_bytes(), 0u);

  provider.release_memory();
  EXPECT_EQ(provider.size(), 0u);
  EXPECT_EQ(provider.memory_bytes(), 0u);
  EXPECT_EQ(provider.scratch_bytes(), 0u);

  Result<UvProvider::Provided> next = provider.provide(small.request(eye, 2));
  ASSERT_TRUE(next) << next.error().message;
  EXPECT_FALSE(next->reused);
  EXPECT_LT((provider.memory_bytes() + provider.scratch_bytes()) * 10, large_bytes);
  UvProvider fresh(1, 2);
  Result<UvProvider::Provided> theirs = fresh.provide(small.request(eye, 2));
  ASSERT_TRUE(theirs);
  EXPECT_TRUE(same_buffer(next->lease.buffer(), theirs->lease.buffer()));
}

}  // namespace
}  // namespace envmap
