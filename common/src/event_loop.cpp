#include "common/event_loop.h"

#include <cerrno>
#include <cstring>
#include <string>

namespace envmap {

Result<EventLoop> EventLoop::create() {
  EventLoop loop;
  loop.epoll_.reset(::epoll_create1(EPOLL_CLOEXEC));
  if (!loop.epoll_) return Error{std::string("epoll_create1: ") + std::strerror(errno)};
  return loop;
}

Result<EventLoop::Token> EventLoop::add(int fd, uint32_t events, Handler handler) {
  const Token token = next_token_++;
  epoll_event ev{};
  ev.events = events;
  ev.data.u64 = token;
  if (::epoll_ctl(epoll_.get(), EPOLL_CTL_ADD, fd, &ev) != 0)
    return Error{"epoll_ctl(ADD, fd " + std::to_string(fd) + "): " + std::strerror(errno)};
  entries_.emplace(token, Entry{fd, events, std::make_unique<Handler>(std::move(handler))});
  return token;
}

Status EventLoop::modify(Token token, uint32_t events) {
  auto it = entries_.find(token);
  if (it == entries_.end()) return Error{"epoll: unknown token"};
  if (it->second.events == events) return ok_status();  // the common case costs no syscall
  epoll_event ev{};
  ev.events = events;
  ev.data.u64 = token;
  if (::epoll_ctl(epoll_.get(), EPOLL_CTL_MOD, it->second.fd, &ev) != 0)
    return Error{"epoll_ctl(MOD, fd " + std::to_string(it->second.fd) + "): " + std::strerror(errno)};
  it->second.events = events;
  return ok_status();
}

void EventLoop::remove(Token token) {
  auto it = entries_.find(token);
  if (it == entries_.end()) return;
  // Fails only if the fd is already closed, which removed it from the epoll set anyway.
  ::epoll_ctl(epoll_.get(), EPOLL_CTL_DEL, it->second.fd, nullptr);
  if (dispatching_) graveyard_.push_back(std::move(it->second.handler));
  entries_.erase(it);
}

bool EventLoop::contains(Token token) const { return entries_.count(token) != 0; }

Result<int> EventLoop::run_once(int timeout_ms) {
  const int n = ::epoll_wait(epoll_.get(), batch_.data(), static_cast<int>(batch_.size()), timeout_ms);
  if (n < 0) {
    if (errno == EINTR) return 0;
    return Error{std::string("epoll_wait: ") + std::strerror(errno)};
  }
  dispatching_ = true;
  for (int i = 0; i < n; ++i) {
    auto it = entries_.find(batch_[static_cast<size_t>(i)].data.u64);
    if (it == entries_.end()) continue;  // removed earlier in this batch
    // remove() parks the handler in the graveyard rather than destroying it, and the Handler object
    // itself never moves, so it stays valid while it runs even if it removes itself.
    Handler* h = it->second.handler.get();
    (*h)(batch_[static_cast<size_t>(i)].events);
  }
  dispatching_ = false;
  graveyard_.clear();
  return n;
}

}  // namespace envmap
