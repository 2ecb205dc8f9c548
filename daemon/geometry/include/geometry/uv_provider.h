// The one place a process makes UV buffers and keeps them: a UvGenerator (with its worker pool) and a
// small least-recently-used cache of the buffers it made, which renders and thin clients' get_uvs
// share. In the daemon it lives on its own thread, so the UV buffer of the next render is made while
// the GL thread draws the current one; a standalone gl::Renderer keeps one of its own.
//
// What a buffer depends on is the key: the mirror (an id the caller changes whenever the mesh does),
// the object transform, the eye and the UV options other than view culling, compared bit for bit
// (floats included: a hit is the buffer the generator would make; -0 against +0 merely misses). Not
// the view direction, the field of view or the image size. View culling is what the entry was made
// for instead: a buffer culled to a pyramid serves every request whose view lies inside that pyramid
// (a render culls to its view widened by a margin, so small turns of the head hit), and an unculled
// buffer serves every request with its key.
//
// Buffers are handed out as leases: a lease keeps its buffer alive and unchanged while it is held,
// on any thread, even after the cache evicted or cleared the entry. A buffer is generated into spare
// storage and enters the cache only once it is whole, so a failed generation evicts nothing; the
// evicted buffer's storage, unless a lease holds it, is the next spare, so a steady stream of misses
// stops allocating once the buffers have grown (a 10^6-triangle buffer is tens of MiB, whose first
// touch costs milliseconds).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/mesh.h"
#include "geometry/mesh_clusters.h"
#include "geometry/transform.h"
#include "geometry/uv_buffer.h"
#include "geometry/uv_generator.h"
#include "geometry/view_pyramid.h"

namespace envmap {

// What UvGenerator::generate reads besides the mesh itself, which mirror_id stands for; the view
// culling of `options` excluded.
class UvKey {
 public:
  static UvKey make(uint64_t mirror_id, const ObjectTransform& transform, glm::vec3 eye, const UvOptions& options);
  friend bool operator==(const UvKey&, const UvKey&) = default;

 private:
  // mirror id (2 words), model (16), eye (3), layout (3), cull, edge angle, depth, box (1 + 9),
  // fast path, max_direction_error.
  static constexpr size_t kWords = 2 + 16 + 3 + 3 + 3 + 10 + 1 + 1;
  std::array<uint32_t, kWords> words_{};
};

// One buffer the provider made, held; an empty lease holds nothing. Copies share the hold; the last
// one to go lets the provider reuse the storage. Safe to hold and drop on any thread.
class UvLease {
 public:
  UvLease() = default;
  ~UvLease() { reset(); }
  UvLease(const UvLease& other) : UvLease(other.slot_) {}
  UvLease& operator=(const UvLease& other);
  UvLease(UvLease&& other) noexcept : slot_(std::move(other.slot_)) {}
  UvLease& operator=(UvLease&& other) noexcept;

  explicit operator bool() const { return slot_ != nullptr; }
  const UvBuffer& buffer() const { return slot_->buffer; }
  // The options it was made with (view culling included).
  const UvOptions& options() const { return slot_->options; }
  // Unique among every buffer made in this process: equal serials, the same bits (a GL upload of
  // the buffer is still current).
  uint64_t serial() const { return slot_->serial; }
  void reset();

 private:
  friend class UvProvider;
  struct Slot {
    UvBuffer buffer;
    UvOptions options;
    uint64_t serial = 0;
    std::atomic<int> leases{0};
  };
  explicit UvLease(std::shared_ptr<Slot> slot);
  std::shared_ptr<Slot> slot_;
};

struct UvRequest {
  const Mesh& mesh;
  const MeshClusters* clusters = nullptr;  // built from `mesh` (UvGenerator::generate)
  uint64_t mirror_id = 0;                  // changes whenever the mesh does
  const ObjectTransform& transform;
  glm::vec3 eye{0.0f};
  // With view_culling set, the buffer is culled to it, and is for views inside it.
  UvOptions options;
  // The view the buffer must cover: a culled entry serves the request when its pyramid contains
  // this. Without it only unculled entries serve (a thin client's buffer covers every view).
  std::optional<ViewPyramid> view;
  UvLimits limits{};  // not part of the key: a cached buffer costs no work
};

class UvProvider {
 public:
  // `threads` as UvGenerator takes them (0: one per hardware thread); at least one cache entry.
  UvProvider(unsigned threads, size_t cache_entries);

  struct Provided {
    UvLease lease;
    bool reused = false;       // served from the cache
    double generate_ms = 0.0;  // the generation's time (0 when reused)
  };
  // A cached buffer that serves `request`, or a new one. A failed generation (a limit, a cancel, a
  // mesh or eye the generator refuses) changes no entry and fails with the generator's error.
  Result<Provided> provide(const UvRequest& request);
  // The cached buffer that serves `request`, or an empty lease; a hit counts.
  UvLease find(const UvRequest& request);
  // A new buffer for `request`, cached, without looking for one first: for a caller that looked
  // (find) and reserves memory only on a miss. Fails as provide() does.
  Result<Provided> generate(const UvRequest& request);

  // Everything depends on the mirror: a new one (or a new atlas layout) empties the cache; the
  // entries keep their storage for the next buffers.
  void clear();
  // The same, and the storage goes back to the allocator: when the memory budget needs it. Buffers
  // still leased stay with their holders.
  void clear_and_free();
  // clear_and_free, and the generator's scratch too: for a new mirror, whose buffers and scratch may
  // be much smaller than the last one's (nothing sized for a mesh that is gone stays allocated).
  void release_memory();
  // The storage the cache's entries hold (their capacity) and the generator's scratch.
  uint64_t memory_bytes() const;
  uint64_t scratch_bytes() const { return generator_.scratch_bytes(); }
  // Buffers served from the cache, and buffers generated (successful generations only).
  uint64_t hits() const { return hits_; }
  uint64_t generations() const { return generations_; }
  size_t size() const;

 private:
  struct Entry {
    UvKey key;
    std::optional<ViewPyramid> culled_to;
    std::shared_ptr<UvLease::Slot> slot;
    uint64_t last_used = 0;  // 0: empty
  };
  Entry* find_entry(const UvKey& key, const std::optional<ViewPyramid>& view);
  // Storage nobody else holds for the next generation, emptied.
  std::shared_ptr<UvLease::Slot> take_spare();

  UvGenerator generator_;
  std::vector<Entry> entries_;
  // What the next buffer is generated into: an evicted entry's storage (unless a lease holds it).
  std::shared_ptr<UvLease::Slot> spare_;
  uint64_t clock_ = 0;
  uint64_t hits_ = 0;
  uint64_t generations_ = 0;
};

}  // namespace envmap
