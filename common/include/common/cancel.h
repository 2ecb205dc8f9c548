// A stop request for long CPU work (UV generation, the ray tracer): set by another thread (a
// disconnect, a newer pose, SIGTERM), polled by the job at points where it can drop what it has and
// return an Error of kind Cancelled. Polling is a plain acquire load, cheap enough for every few
// thousand elements; the job does not wait for anything.
//
// polls() counts the polls, so a watchdog can tell a slow job (the count keeps rising) from a hung
// one (it stops), without the job reporting progress any other way. One token may serve any number
// of jobs, polled from any number of threads at once; it is never reset: a new job takes a new token.
#pragma once

#include <atomic>
#include <cstdint>

namespace envmap {

class CancelToken {
 public:
  // Release: whatever the requesting thread wrote before (the reason, say) is visible to a job that
  // sees the request.
  void request_stop() noexcept { stop_.store(true, std::memory_order_release); }
  // Acquire; also bumps polls(). Relaxed counting: the count orders nothing, it only has to rise.
  bool stop_requested() const noexcept {
    polls_.fetch_add(1, std::memory_order_relaxed);
    return stop_.load(std::memory_order_acquire);
  }
  // How often the job polled so far.
  uint64_t polls() const noexcept { return polls_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> stop_{false};
  mutable std::atomic<uint64_t> polls_{0};
};

// Polls `token` where there may be none: no token never stops.
inline bool stop_requested(const CancelToken* token) noexcept { return token != nullptr && token->stop_requested(); }

}  // namespace envmap
