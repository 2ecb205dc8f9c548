// Notifier against a NOTIFY_SOCKET harness: a datagram socket in a temporary directory that receives
// what systemd would.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <gtest/gtest.h>
#include <cstdlib>

#include "common/unique_fd.h"
#include "kiosk/notifier.h"
#include "kiosk/watchdog_pinger.h"
#include "kiosk_test_support.h"

using namespace envmap::kiosk;
using envmap::UniqueFd;

namespace {

class NotifyHarness {
 public:
  NotifyHarness() {
    path_ = (kiosk_test::fresh_dir("notify") / "notify.sock").string();
    sock_.reset(socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path_.c_str());
    EXPECT_EQ(bind(sock_.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    setenv("NOTIFY_SOCKET", path_.c_str(), 1);
  }
  ~NotifyHarness() {
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
  }
  // The next datagram, or "" after timeout_ms.
  std::string next(int timeout_ms = 2000) {
    pollfd p{sock_.get(), POLLIN, 0};
    if (poll(&p, 1, timeout_ms) != 1) return "";
    char buf[4096];
    const ssize_t n = recv(sock_.get(), buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<size_t>(n)) : "";
  }

 private:
  std::string path_;
  UniqueFd sock_;
};

}  // namespace

TEST(Notifier, ReadyStatusWatchdogReachTheNotifySocket) {
  NotifyHarness harness;
  auto n = make_systemd_notifier();
  n->status("creating GL context");
  EXPECT_EQ(harness.next(), "STATUS=creating GL context");
  n->ready();
  EXPECT_EQ(harness.next(), "READY=1");
  n->watchdog();
  EXPECT_EQ(harness.next(), "WATCHDOG=1");
  n->status("two\nlines");
  EXPECT_EQ(harness.next(), "STATUS=two lines");
  n->reloading();
  EXPECT_EQ(harness.next(), "RELOADING=1");
  n->stopping();
  EXPECT_EQ(harness.next(), "STOPPING=1");
}

TEST(Notifier, WatchdogIntervalOnlyForThisPid) {
  NotifyHarness harness;
  setenv("WATCHDOG_USEC", "4000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  auto n = make_systemd_notifier();
  ASSERT_TRUE(n->watchdog_interval().has_value());
  EXPECT_EQ(n->watchdog_period()->count(), 2000000);
  setenv("WATCHDOG_PID", "1", 1);  // meant for another process
  EXPECT_FALSE(make_systemd_notifier()->watchdog_interval().has_value());
}

TEST(Notifier, PeriodicWatchdogFromThePinger) {
  NotifyHarness harness;
  setenv("WATCHDOG_USEC", "100000", 1);  // 100 ms: a ping every 50 ms
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  auto n = make_systemd_notifier();
  WatchdogPinger pinger(*n);
  ASSERT_TRUE(pinger.start().ok());
  ASSERT_TRUE(pinger.enabled());
  EXPECT_EQ(harness.next(), "WATCHDOG=1");  // at start
  for (int i = 0; i < 3; ++i) {
    pollfd p{pinger.fd(), POLLIN, 0};
    ASSERT_EQ(poll(&p, 1, 1000), 1);
    pinger.dispatch();
    EXPECT_EQ(harness.next(), "WATCHDOG=1");
  }
}

TEST(Notifier, OutsideSystemdEverythingIsANoOp) {
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  auto n = make_systemd_notifier();
  n->ready();
  n->watchdog();
  EXPECT_FALSE(n->watchdog_interval());
  WatchdogPinger pinger(*n);
  ASSERT_TRUE(pinger.start().ok());
  EXPECT_FALSE(pinger.enabled());
}

// Tests elsewhere check the daemon through FakeNotifier: it must record exactly the datagrams the
// systemd notifier sends for the same calls, and derive the same watchdog period.
TEST(Notifier, TheFakeRecordsWhatTheSystemdNotifierSends) {
  NotifyHarness harness;
  setenv("WATCHDOG_USEC", "10000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  auto real = make_systemd_notifier();
  FakeNotifier fake(std::chrono::seconds(10));
  for (Notifier* n : {static_cast<Notifier*>(real.get()), static_cast<Notifier*>(&fake)}) {
    n->status("up");
    n->ready();
    n->status("two\nlines");
    n->watchdog();
    n->reloading();
    n->stopping();
  }
  std::vector<std::string> sent;
  for (size_t i = 0; i < fake.messages.size(); ++i) sent.push_back(harness.next());
  EXPECT_EQ(harness.next(50), "") << "the systemd notifier sent more than the fake recorded";
  EXPECT_EQ(fake.messages, sent);
  EXPECT_EQ(fake.messages.front(), "STATUS=up");
  ASSERT_TRUE(real->watchdog_period() && fake.watchdog_period());
  EXPECT_EQ(*fake.watchdog_period(), *real->watchdog_period());
  EXPECT_EQ(real->watchdog_period()->count(), 5000000);
}
