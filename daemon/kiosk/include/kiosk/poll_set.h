// A readiness set: one pollable fd (an epoll instance) over a few others, plus a periodic timerfd
// and an eventfd, so a kiosk feature with several sources (line events and a heartbeat; camera frames
// and a refresh tick) hands the daemon's event loop a single fd to watch.
#pragma once

#include <chrono>
#include <cstdint>

#include "common/result.h"
#include "common/unique_fd.h"

namespace envmap::kiosk {

// An epoll fd; add() watches another fd for EPOLLIN under a caller-chosen tag, ready() lists the tags
// that are readable now without blocking. The epoll fd itself is readable while any member is.
class PollSet {
 public:
  static Result<PollSet> create();
  Status add(int fd, uint32_t tag);
  // Tags readable now (at most 16 at once: far more than any user here has).
  Result<uint32_t> ready_mask() const;  // bit `tag` set for each ready member (tag < 32)
  int fd() const { return epoll_.get(); }

 private:
  UniqueFd epoll_;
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
