// Internal to the UV generator: how one generate() keeps to its UvLimits while tasks on several
// threads grow buffers of their own, and how those tasks notice a cancel or another task's failure.
//
// Limits are checked as the buffers grow, never after: a task counts every element before it adds
// it. An atomic add per element would serialise the fast path's threads on one cache line, so each
// task counts privately and publishes its count to the shared total every kPublishEvery elements, and
// at every element once the total nears the limit (its private headroom is the room left divided
// among the threads). The published total only counts elements the buffer needs, so a task that
// finds it past the limit is right (the whole buffer would be larger) and no call that fits is ever
// stopped: a limit of exactly the buffer's size passes, one less fails, whatever the thread count.
// Between the first task crossing a limit and the others noticing, the tasks together hold at most
// the limit plus (threads - 1) * kPublishEvery elements; every vector's capacity is also capped at
// its limit (reserve_within), so nothing grows to the size the mesh would have produced.
//
// Cancel polls go through one StopFlag per call: the first task to see the token (or to fail a
// limit) raises the flag, and every task drops its work at its next poll.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/cancel.h"

namespace envmap::uv_detail {

inline constexpr size_t kPublishEvery = 4096;  // elements a task counts before publishing them
inline constexpr size_t kPollBlock = 4096;     // vertices or triangles of a plain pass between polls
// Work units between polls in the triangle pass: a fast-path triangle is 1, a clipped triangle or a
// sub-triangle kClipWork (each costs about that many fast-path triangles).
inline constexpr uint32_t kPollWork = 4096;
inline constexpr uint32_t kClipWork = 16;

// One limit and the total every task has published against it.
struct SharedCount {
  SharedCount(size_t limit_, size_t start, unsigned threads_)
      : limit(limit_), threads(std::max(threads_, 1u)), published(start) {}
  const size_t limit;
  const unsigned threads;  // tasks that may run at once: they share the headroom near the limit
  std::atomic<size_t> published;
};

// One task's count against a SharedCount.
class TaskCount {
 public:
  explicit TaskCount(SharedCount& shared) : shared_(&shared) {}
  // Counts n more elements; false when the buffer would then hold more than the limit (the caller
  // adds nothing and fails). Inline and branch-only until the private headroom runs out.
  bool take(size_t n) {
    if (pending_ + n <= headroom_) {
      pending_ += n;
      return true;
    }
    return publish(n);
  }
  // The total the failed take() found, counting its own n: what the buffer would have reached.
  size_t reached() const { return reached_; }

 private:
  bool publish(size_t n);
  SharedCount* shared_;
  size_t pending_ = 0;   // counted, not yet published
  size_t headroom_ = 0;  // pending_ may grow to this before the next publish
  size_t reached_ = 0;
};

// The stop flag of one generate(): raised by a cancel request or by a task that failed a limit.
class StopFlag {
 public:
  explicit StopFlag(const CancelToken* cancel) : cancel_(cancel) {}
  // Whether to stop now; polls the token (once raised, the flag answers without it).
  bool poll() {
    if (stopped_.load(std::memory_order_relaxed)) return true;
    if (!stop_requested(cancel_)) return false;
    stopped_.store(true, std::memory_order_relaxed);
    return true;
  }
  void raise() { stopped_.store(true, std::memory_order_relaxed); }
  bool raised() const { return stopped_.load(std::memory_order_relaxed); }

 private:
  const CancelToken* cancel_;
  std::atomic<bool> stopped_{false};
};

// Makes room for n elements (n <= cap), growing geometrically as push_back would but never past
// `cap`, the most elements the limits let this vector hold. reserve() allocates exactly what it is
// asked for, where resize() and push_back() may double past the limit.
template <class T>
void reserve_within(std::vector<T>& v, size_t n, size_t cap) {
  if (n <= v.capacity()) return;
  constexpr size_t kMinCapacity = 64;
  v.reserve(std::max(n, std::min(cap, std::max(2 * v.capacity(), kMinCapacity))));
}

}  // namespace envmap::uv_detail
