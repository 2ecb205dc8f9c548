#include "server/signals.h"

#include <gtest/gtest.h>
#include <unistd.h>

namespace envmap::server {
namespace {

TEST(Signals, ArriveThroughTheSignalFdNotAHandler) {
  Result<UniqueFd> fd = open_signal_fd();
  ASSERT_TRUE(fd) << fd.error().message;
  EXPECT_EQ(read_signal(fd->get()), 0);      // nothing pending
  ASSERT_EQ(::kill(::getpid(), SIGHUP), 0);  // blocked: queued, not delivered
  EXPECT_EQ(read_signal(fd->get()), SIGHUP);
  ASSERT_EQ(::kill(::getpid(), SIGTERM), 0);
  EXPECT_EQ(read_signal(fd->get()), SIGTERM);
}

TEST(Signals, SigpipeIsIgnored) {
  ignore_sigpipe();
  ASSERT_EQ(::kill(::getpid(), SIGPIPE), 0);
  SUCCEED();  // still alive
}

}  // namespace
}  // namespace envmap::server
