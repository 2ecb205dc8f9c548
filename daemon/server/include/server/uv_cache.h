// A small cache of UV buffers keyed on exactly what a UV buffer depends on: the mirror mesh (by the
// scene's generation number), the object transform, the eye position and the UV options (atlas
// layout, culling, subdivision, box projection). Not on the view direction, the field of view or the
// image size: a client that only turns its head hits the cache.
//
// Keys compare bit for bit (floats included): a hit is guaranteed to be the buffer the generator
// would make, and -0 vs +0 merely misses. Entries are least-recently-used; an evicted entry's storage
// is reused by the next insert, so a steady stream of misses does not allocate once buffers have grown.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/transform.h"
#include "geometry/uv_buffer.h"
#include "geometry/uv_generator.h"

namespace envmap::server {

class UvCacheKey {
 public:
  static UvCacheKey make(uint64_t scene_generation, const ObjectTransform& transform, glm::vec3 eye,
                         const UvOptions& options);
  friend bool operator==(const UvCacheKey&, const UvCacheKey&) = default;

 private:
  // generation (2 words), model (16), eye (3), layout (3), cull, edge angle, depth, box (1 + 9),
  // fast path, view culling (1 + 15), max_direction_error.
  static constexpr size_t kWords = 2 + 16 + 3 + 3 + 3 + 10 + 1 + 16 + 1;
  std::array<uint32_t, kWords> words_{};
};

class UvCache {
 public:
  explicit UvCache(size_t capacity = 8);

  // The cached buffer for `key`, or nullptr. A hit counts and makes the entry most recent.
  const UvBuffer* find(const UvCacheKey& key);
  // A buffer for `key` to fill (its previous content is garbage), replacing the least recent entry.
  // Call only after find() missed; a failed fill must be followed by erase(key).
  UvBuffer& insert(const UvCacheKey& key);
  void erase(const UvCacheKey& key);

  // find(), or insert() and `generate` into it; a failed generate leaves no entry.
  Result<const UvBuffer*> get_or_generate(const UvCacheKey& key, const std::function<Status(UvBuffer&)>& generate);

  // Everything depends on the scene: a new scene or environment layout empties the cache (the
  // entries keep their storage for the next buffers).
  void clear();
  // The same, and the storage goes back to the allocator: when the memory budget needs it.
  void clear_and_free();
  // The storage the entries hold (their capacity), for the memory budget.
  uint64_t memory_bytes() const;

  size_t size() const;
  size_t capacity() const { return entries_.size(); }
  uint64_t hits() const { return hits_; }
  uint64_t misses() const { return misses_; }

 private:
  struct Entry {
    UvCacheKey key;
    UvBuffer buffer;
    uint64_t last_used = 0;  // 0: empty slot
  };
  std::vector<Entry> entries_;
  uint64_t clock_ = 0;
  uint64_t hits_ = 0;
  uint64_t misses_ = 0;
};

}  // namespace envmap::server
