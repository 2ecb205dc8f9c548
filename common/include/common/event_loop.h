// A small epoll loop: descriptors with a handler each, level-triggered.
//
// Plain epoll (with signalfd and timerfd for signals and ticks, signals.h) rather than sd-event: the
// loop needs five calls, nothing here wants sd-event's extras (child watching, priorities, inotify),
// and keeping libsystemd out of the transport lets the unit tests and other init systems use it as is.
//
// Registrations are named by 64-bit tokens that are never reused. An event whose registration was
// removed earlier in the same epoll_wait batch finds no handler and is dropped, so a handler may remove
// any registration (its own included) without a dangling pointer: removed handlers are destroyed only
// after the batch.
#pragma once

#include <sys/epoll.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <vector>

#include "common/result.h"
#include "common/unique_fd.h"

namespace envmap {

class EventLoop {
 public:
  using Token = uint64_t;
  using Handler = std::function<void(uint32_t events)>;  // EPOLLIN, EPOLLOUT, EPOLLHUP, EPOLLERR...

  static Result<EventLoop> create();
  EventLoop(EventLoop&&) noexcept = default;
  EventLoop& operator=(EventLoop&&) noexcept = default;

  // The loop does not own `fd`; remove it before closing it.
  Result<Token> add(int fd, uint32_t events, Handler handler);
  Status modify(Token token, uint32_t events);
  void remove(Token token);
  bool contains(Token token) const;
  size_t size() const { return entries_.size(); }
  // The epoll fd: readable while any registration is ready, so a loop can be watched from another
  // (the kiosk's PollSet hands the daemon's loop one fd for several sources this way).
  int fd() const { return epoll_.get(); }

  // Waits up to timeout_ms (-1: forever, 0: poll) and runs the handlers of what is ready. EINTR is
  // not an error. Returns the number of events seen.
  Result<int> run_once(int timeout_ms);

 private:
  EventLoop() = default;
  struct Entry {
    int fd = -1;
    uint32_t events = 0;
    std::unique_ptr<Handler> handler;  // heap-held: it must not move while it runs
  };
  UniqueFd epoll_;
  Token next_token_ = 1;
  std::unordered_map<Token, Entry> entries_;
  std::vector<std::unique_ptr<Handler>> graveyard_;  // removed during a batch, destroyed after it
  std::vector<epoll_event> batch_ = std::vector<epoll_event>(64);
  bool dispatching_ = false;
};

}  // namespace envmap
