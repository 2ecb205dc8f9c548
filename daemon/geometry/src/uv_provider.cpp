#include "geometry/uv_provider.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cstring>

#include <glm/gtc/type_ptr.hpp>

namespace envmap {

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

// Serials of every provider's buffers: one count, so that a renderer drawing buffers of two providers
// (its own and a caller's) never mistakes one upload for another.
std::atomic<uint64_t> g_next_serial{1};

}  // namespace

UvKey UvKey::make(uint64_t mirror_id, const ObjectTransform& transform, glm::vec3 eye, const UvOptions& options) {
  UvKey key;
  WordWriter w(key.words_.data());
  w.u(static_cast<uint32_t>(mirror_id));
  w.u(static_cast<uint32_t>(mirror_id >> 32));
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
  // Every UvOptions field but view_culling (the entry's own) is part of the key: a field left out
  // would serve one request's buffer for another's.
  w.u(options.fast_path ? 1u : 0u);
  w.f(options.max_direction_error);
  assert(w.count() == kWords);
  return key;
}

UvLease::UvLease(std::shared_ptr<Slot> slot) : slot_(std::move(slot)) {
  if (slot_) slot_->leases.fetch_add(1, std::memory_order_relaxed);
}

UvLease& UvLease::operator=(const UvLease& other) {
  if (this != &other) {
    reset();
    slot_ = other.slot_;
    if (slot_) slot_->leases.fetch_add(1, std::memory_order_relaxed);
  }
  return *this;
}

UvLease& UvLease::operator=(UvLease&& other) noexcept {
  if (this != &other) {
    reset();
    slot_ = std::move(other.slot_);
  }
  return *this;
}

void UvLease::reset() {
  // Release: the holder's reads of the buffer happen before the provider, having seen the count
  // fall to zero (acquire), writes the next buffer into the same storage.
  if (slot_) slot_->leases.fetch_sub(1, std::memory_order_release);
  slot_.reset();
}

UvProvider::UvProvider(unsigned threads, size_t cache_entries)
    : generator_(threads), entries_(std::max<size_t>(cache_entries, 1)) {}

UvProvider::Entry* UvProvider::find_entry(const UvKey& key, const std::optional<ViewPyramid>& view) {
  for (Entry& e : entries_) {
    if (e.last_used == 0 || !(e.key == key)) continue;
    if (e.culled_to && !(view && contains(*e.culled_to, *view))) continue;
    return &e;
  }
  return nullptr;
}

UvLease UvProvider::find(const UvRequest& request) {
  Entry* e = find_entry(UvKey::make(request.mirror_id, request.transform, request.eye, request.options), request.view);
  if (!e) return UvLease{};
  e->last_used = ++clock_;
  ++hits_;
  return UvLease(e->slot);
}

std::shared_ptr<UvLease::Slot> UvProvider::take_spare() {
  // Storage a lease still reads cannot be written: its holder keeps it, generation gets new storage.
  if (!spare_ || spare_->leases.load(std::memory_order_acquire) != 0) spare_ = std::make_shared<UvLease::Slot>();
  spare_->buffer.clear();  // keeps the vectors' capacity
  return spare_;
}

Result<UvProvider::Provided> UvProvider::provide(const UvRequest& request) {
  if (UvLease hit = find(request)) return Provided{.lease = std::move(hit), .reused = true};
  return generate(request);
}

Result<UvProvider::Provided> UvProvider::generate(const UvRequest& request) {
  // Generated into the spare storage, so that a failure evicts nothing.
  std::shared_ptr<UvLease::Slot> slot = take_spare();
  const auto start = std::chrono::steady_clock::now();
  if (Status s = generator_.generate(request.mesh, request.transform, request.eye, request.options, slot->buffer,
                                     request.limits, request.clusters);
      !s)
    return s.error();  // the spare keeps its storage for the next one
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  slot->options = request.options;
  slot->serial = g_next_serial.fetch_add(1, std::memory_order_relaxed);
  // The least recent entry (an empty one has last_used 0) takes the buffer; its storage is the spare.
  Entry& victim = *std::min_element(entries_.begin(), entries_.end(),
                                    [](const Entry& a, const Entry& b) { return a.last_used < b.last_used; });
  spare_ = std::move(victim.slot);
  victim.slot = slot;
  victim.key = UvKey::make(request.mirror_id, request.transform, request.eye, request.options);
  victim.culled_to = request.options.view_culling;
  victim.last_used = ++clock_;
  ++generations_;
  return Provided{.lease = UvLease(std::move(slot)), .reused = false, .generate_ms = ms};
}

void UvProvider::clear() {
  for (Entry& e : entries_) e.last_used = 0;
}

void UvProvider::clear_and_free() {
  for (Entry& e : entries_) {
    e.last_used = 0;
    e.slot.reset();
  }
  spare_.reset();
}

void UvProvider::release_memory() {
  clear_and_free();
  generator_.release_scratch();
}

uint64_t UvProvider::memory_bytes() const {
  auto bytes = [](const std::shared_ptr<UvLease::Slot>& slot) {
    return slot ? uint64_t{slot->buffer.vertices.capacity()} * sizeof(UvVertex) +
                      uint64_t{slot->buffer.indices.capacity()} * sizeof(uint32_t)
                : 0;
  };
  uint64_t n = bytes(spare_);
  for (const Entry& e : entries_) n += bytes(e.slot);
  return n;
}

size_t UvProvider::size() const {
  return static_cast<size_t>(
      std::count_if(entries_.begin(), entries_.end(), [](const Entry& e) { return e.last_used != 0; }));
}

}  // namespace envmap
