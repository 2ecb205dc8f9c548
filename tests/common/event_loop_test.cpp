#include "common/event_loop.h"

#include <gtest/gtest.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cstdint>
#include <memory>

#include "common/unique_fd.h"
#include "socket_pair.h"

namespace envmap {
namespace {

void signal_eventfd(int fd) {
  const uint64_t one = 1;
  ASSERT_EQ(::write(fd, &one, sizeof one), static_cast<ssize_t>(sizeof one));
}

TEST(EventLoop, RunsTheHandlerOfAReadyDescriptor) {
  Result<EventLoop> loop = EventLoop::create();
  ASSERT_TRUE(loop) << loop.error().message;
  UniqueFd efd(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  int calls = 0;
  Result<EventLoop::Token> token = loop->add(efd.get(), EPOLLIN, [&](uint32_t events) {
    EXPECT_TRUE(events & EPOLLIN);
    uint64_t v;
    ASSERT_EQ(::read(efd.get(), &v, sizeof v), 8);
    ++calls;
  });
  ASSERT_TRUE(token);
  Result<int> idle = loop->run_once(0);
  ASSERT_TRUE(idle);
  EXPECT_EQ(idle.value(), 0);
  signal_eventfd(efd.get());
  ASSERT_TRUE(loop->run_once(1000));
  EXPECT_EQ(calls, 1);
}

TEST(EventLoop, AHandlerMayRemoveItselfAndOthersInTheSameBatch) {
  Result<EventLoop> loop = EventLoop::create();
  ASSERT_TRUE(loop);
  UniqueFd a(::eventfd(1, EFD_NONBLOCK | EFD_CLOEXEC)), b(::eventfd(1, EFD_NONBLOCK | EFD_CLOEXEC));
  EventLoop::Token ta = 0, tb = 0;
  int calls = 0;
  // Each handler owns a sentinel through a shared_ptr (copies of the closure share it), so the
  // sentinel lives exactly as long as the loop keeps some copy of that handler.
  struct Sentinel {
    bool* alive;
    explicit Sentinel(bool* flag) : alive(flag) { *alive = true; }
    ~Sentinel() { *alive = false; }
  };
  bool a_alive = false, b_alive = false;
  // Whichever runs first removes both: the other must not run in this batch, and the running
  // closure (its captures included) must outlive its own remove().
  auto make_handler = [&](bool* alive) {
    return [&, sentinel = std::make_shared<Sentinel>(alive)](uint32_t) {
      ++calls;
      loop->remove(ta);
      loop->remove(tb);
      EXPECT_TRUE(*sentinel->alive) << "the running handler was destroyed by its own remove()";
    };
  };
  ta = loop->add(a.get(), EPOLLIN, make_handler(&a_alive)).value();
  tb = loop->add(b.get(), EPOLLIN, make_handler(&b_alive)).value();
  ASSERT_TRUE(a_alive && b_alive);
  ASSERT_TRUE(loop->run_once(1000));
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(loop->size(), 0u);
  EXPECT_FALSE(loop->contains(ta));
  // ...and once the batch is over, both removed handlers are released, not leaked.
  EXPECT_FALSE(a_alive);
  EXPECT_FALSE(b_alive);
}

TEST(EventLoop, ModifySwitchesInterest) {
  Result<EventLoop> loop = EventLoop::create();
  ASSERT_TRUE(loop);
  UniqueFd x, y;
  test::socket_pair(x, y);
  uint32_t seen = 0;
  EventLoop::Token t = loop->add(x.get(), EPOLLIN, [&](uint32_t ev) { seen |= ev; }).value();
  ASSERT_TRUE(loop->run_once(0));
  EXPECT_EQ(seen, 0u);  // nothing to read, and EPOLLOUT not asked for
  ASSERT_TRUE(loop->modify(t, EPOLLIN | EPOLLOUT));
  ASSERT_TRUE(loop->run_once(1000));
  EXPECT_TRUE(seen & EPOLLOUT);
  EXPECT_FALSE(loop->modify(t + 100, EPOLLIN));  // an unknown token is an error, not a crash
}

}  // namespace
}  // namespace envmap
