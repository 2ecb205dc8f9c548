#include "server/uv_cache.h"

#include <algorithm>
#include <cassert>
#include <cstring>

#include <glm/gtc/type_ptr.hpp>

namespace envmap::server {

namespace {

// Appends values as their bit patterns.
class WordWriter {
 public:
  explicit WordWriter(uint32_t* out) : out_(out) {}
  void f(float v) { std::memcpy(out_ + n_++, &v, sizeof v); }
  void u(uint32_t v) { out_[n_++] = v; }
  void v3(glm::vec3 v) { f(v.x), f(v.y), f(v.z); }
  size_t count() const { return n_; }

 private:
  uint32_t* out_;
  size_t n_ = 0;
};

}  // namespace

UvCacheKey UvCacheKey::make(uint64_t scene_generation, const ObjectTransform& transform, glm::vec3 eye,
                            const UvOptions& options) {
  UvCacheKey key;
  WordWriter w(key.words_.data());
  w.u(static_cast<uint32_t>(scene_generation));
  w.u(static_cast<uint32_t>(scene_generation >> 32));
  const float* m = glm::value_ptr(transform.model());
  for (int i = 0; i < 16; ++i) w.f(m[i]);
  w.v3(eye);
  w.u(static_cast<uint32_t>(options.layout.face_size));
  w.u(static_cast<uint32_t>(options.layout.gutter));
  w.u(static_cast<uint32_t>(options.layout.arrangement));
  w.u(options.cull_backfaces ? 1u : 0u);
  w.f(options.max_edge_angle_deg);
  w.u(static_cast<uint32_t>(options.max_subdivision_depth));
  w.u(options.box_projection ? 1u : 0u);
  const BoxProjection box =
      options.box_projection.value_or(BoxProjection{glm::vec3(0.0f), glm::vec3(0.0f), glm::vec3(0.0f)});
  w.v3(box.min);
  w.v3(box.max);
  w.v3(box.centre);
  // Every UvOptions field is part of the key: a field left out would serve one request's buffer for another's.
  w.u(options.fast_path ? 1u : 0u);
  w.u(options.view_culling ? 1u : 0u);
  const ViewPyramid view = options.view_culling.value_or(ViewPyramid{});
  w.v3(view.apex);
  for (const glm::vec3& n : view.inward) w.v3(n);
  w.f(options.max_direction_error);
  assert(w.count() == kWords);
  return key;
}

UvCache::UvCache(size_t capacity) : entries_(std::max<size_t>(capacity, 1)) {}

const UvBuffer* UvCache::find(const UvCacheKey& key) {
  for (Entry& e : entries_)
    if (e.last_used != 0 && e.key == key) {
      e.last_used = ++clock_;
      ++hits_;
      return &e.buffer;
    }
  ++misses_;
  return nullptr;
}

UvBuffer& UvCache::insert(const UvCacheKey& key) {
  // An empty slot has last_used 0 and so is the oldest.
  Entry* victim = &*std::min_element(entries_.begin(), entries_.end(),
                                     [](const Entry& a, const Entry& b) { return a.last_used < b.last_used; });
  victim->key = key;
  victim->last_used = ++clock_;
  victim->buffer.clear();  // keeps the vectors' capacity
  return victim->buffer;
}

void UvCache::erase(const UvCacheKey& key) {
  for (Entry& e : entries_)
    if (e.last_used != 0 && e.key == key) e.last_used = 0;
}

Result<const UvBuffer*> UvCache::get_or_generate(const UvCacheKey& key,
                                                 const std::function<Status(UvBuffer&)>& generate) {
  if (const UvBuffer* hit = find(key)) return hit;
  UvBuffer& slot = insert(key);
  if (Status s = generate(slot); !s) {
    erase(key);
    return s.error();
  }
  return static_cast<const UvBuffer*>(&slot);
}

void UvCache::clear() {
  for (Entry& e : entries_) e.last_used = 0;
}

void UvCache::clear_and_free() {
  for (Entry& e : entries_) {
    e.last_used = 0;
    e.buffer = UvBuffer{};
  }
}

uint64_t UvCache::memory_bytes() const {
  uint64_t n = 0;
  for (const Entry& e : entries_)
    n += uint64_t{e.buffer.vertices.capacity()} * sizeof(UvVertex) +
         uint64_t{e.buffer.indices.capacity()} * sizeof(uint32_t);
  return n;
}

size_t UvCache::size() const {
  return static_cast<size_t>(
      std::count_if(entries_.begin(), entries_.end(), [](const Entry& e) { return e.last_used != 0; }));
}

}  // namespace envmap::server
