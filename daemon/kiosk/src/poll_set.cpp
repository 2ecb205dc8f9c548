#include "kiosk/poll_set.h"

#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/timerfd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace envmap::kiosk {

static Error errno_error(const char* what) { return Error{std::string(what) + ": " + std::strerror(errno)}; }

Result<PollSet> PollSet::create() {
  Result<EventLoop> loop = EventLoop::create();
  if (!loop) return loop.error();
  return PollSet(std::move(loop.value()));
}

Status PollSet::add(int fd, uint32_t tag) {
  if (tag >= 32) return Error{"PollSet: tag " + std::to_string(tag) + " is not below 32"};
  uint32_t* ready = ready_.get();
  Result<EventLoop::Token> token = loop_.add(fd, EPOLLIN, [ready, tag](uint32_t) { *ready |= 1u << tag; });
  if (!token) return token.error();
  return ok_status();
}

Result<uint32_t> PollSet::ready_mask() {
  *ready_ = 0;
  Result<int> seen = loop_.run_once(0);
  if (!seen) return seen.error();
  return *ready_;
}

Result<UniqueFd> make_periodic_timer(std::chrono::nanoseconds period) {
  UniqueFd fd(timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC));
  if (!fd.valid()) return errno_error("timerfd_create");
  itimerspec spec{};
  spec.it_interval.tv_sec = static_cast<time_t>(period.count() / 1000000000);
  spec.it_interval.tv_nsec = static_cast<long>(period.count() % 1000000000);
  spec.it_value = spec.it_interval;
  if (timerfd_settime(fd.get(), 0, &spec, nullptr) != 0) return errno_error("timerfd_settime");
  return fd;
}

uint64_t drain_timer(int timer_fd) {
  uint64_t expirations = 0;
  if (read(timer_fd, &expirations, sizeof expirations) != sizeof expirations) return 0;
  return expirations;
}

Result<UniqueFd> make_event_flag() {
  UniqueFd fd(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!fd.valid()) return errno_error("eventfd");
  return fd;
}

void signal_event_flag(int fd) {
  const uint64_t one = 1;
  // Can only fail when the counter would overflow, which a flag never gets near.
  [[maybe_unused]] const ssize_t n = write(fd, &one, sizeof one);
}

void clear_event_flag(int fd) {
  uint64_t value = 0;
  [[maybe_unused]] const ssize_t n = read(fd, &value, sizeof value);  // EAGAIN when already clear
}

}  // namespace envmap::kiosk
