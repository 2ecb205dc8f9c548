// A readiness set: one pollable fd (an EventLoop of its own) over a few others, plus a periodic timerfd
// and an eventfd, so a kiosk feature with several sources (line events and a heartbeat; camera frames
// and a refresh tick) hands the daemon's event loop a single fd to watch.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <utility>

#include "common/event_loop.h"
#include "common/result.h"
#include "common/unique_fd.h"

namespace envmap::kiosk {

// Tags over common's EventLoop: add() watches another fd for EPOLLIN under a caller-chosen tag (< 32),
// ready_mask() lists the tags that are readable now without blocking. fd() is the loop's epoll fd,
// readable while any member is.
class PollSet {
 public:
  static Result<PollSet> create();
  Status add(int fd, uint32_t tag);
  Result<uint32_t> ready_mask();  // bit `tag` set for each ready member
  int fd() const { return loop_.fd(); }

 private:
  explicit PollSet(EventLoop loop) : loop_(std::move(loop)) {}
  EventLoop loop_;
  // The handlers set bits here; heap-held so that a moved PollSet's handlers still find it.
  std::unique_ptr<uint32_t> ready_ = std::make_unique<uint32_t>(0);
};

// A CLOCK_MONOTONIC timerfd firing every `period` from now.
Result<UniqueFd> make_periodic_timer(std::chrono::nanoseconds period);
// Reads the expiration count (0 if it had not expired: the fd is non-blocking).
uint64_t drain_timer(int timer_fd);

// Non-blocking eventfd used as a "something is ready" flag: signal() makes it readable, clear() not.
Result<UniqueFd> make_event_flag();
void signal_event_flag(int fd);
void clear_event_flag(int fd);

}  // namespace envmap::kiosk
