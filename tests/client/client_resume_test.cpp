// Resuming (ClientOptions::reconnect): a client that renders in a loop keeps rendering across a
// daemon killed with SIGKILL and started again on the same socket, with no application code for it:
// its next frame arrives after the new daemon listens, and on_event tells Lost ... Resumed.
#include <atomic>
#include <mutex>
#include <thread>

#include "client_test_support.h"

namespace envmapd {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

class RestartableDaemon : public testing::Daemon {
 public:
  void kill() { process().stop(SIGKILL, std::chrono::milliseconds(5000)); }
};

TEST(ClientResume, ARenderLoopGetsItsNextFrameFromARestartedDaemonByItself) {
  RestartableDaemon daemon;
  std::string why;
  if (!daemon.start(why)) GTEST_SKIP() << why;

  std::mutex mutex;
  std::vector<ReconnectEvent::Kind> events;
  ClientOptions options;
  options.reconnect.enabled = true;
  options.reconnect.initial_delay = 20ms;
  options.reconnect.max_delay = 200ms;
  options.reconnect.give_up_after = 120s;
  options.reconnect.on_event = [&](const ReconnectEvent& e) {
    std::lock_guard lock(mutex);
    events.push_back(e.kind);
  };
  Expected<Client> client = Client::connect(daemon.endpoint(), options);
  ASSERT_TRUE(client) << client.error().describe();
  ASSERT_TRUE(client->hello("resume-test")) << daemon.log_text();

  // The application: render, render, render; it never looks at the connection.
  std::atomic<bool> stop{false};
  std::atomic<int> frames{0}, failures{0};
  std::atomic<int64_t> last_frame_ns{0};
  std::string first_failure;
  std::thread loop([&] {
    while (!stop) {
      Expected<Frame> f = client->render({.width = 64, .height = 48});
      if (f) {
        ++frames;
        last_frame_ns = Clock::now().time_since_epoch().count();
      } else if (failures++ == 0) {
        first_failure = f.error().describe();
      }
    }
  });
  const auto wait_until = [](const std::function<bool()>& done, std::chrono::seconds limit) {
    const auto deadline = Clock::now() + limit;
    while (!done() && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
    return done();
  };
  EXPECT_TRUE(wait_until([&] { return frames >= 3; }, 60s));

  daemon.kill();
  std::this_thread::sleep_for(300ms);  // the loop finds the daemon gone and starts retrying
  ASSERT_TRUE(daemon.start(why)) << why;
  const int64_t listening_ns = Clock::now().time_since_epoch().count();
  const bool resumed = wait_until([&] { return last_frame_ns > listening_ns; }, 60s);
  stop = true;
  loop.join();

  ASSERT_TRUE(resumed) << "no frame from the restarted daemon; " << daemon.log_text();
  EXPECT_EQ(failures, 0) << "the application saw an error: " << first_failure;
  std::lock_guard lock(mutex);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front(), ReconnectEvent::Kind::Lost);
  EXPECT_EQ(events.back(), ReconnectEvent::Kind::Resumed);
  std::printf(
      "[ figures ] the render loop's next frame came %.1f ms after the restarted daemon listened "
      "(its socket opens just before READY=1); %zu reconnect events\n",
      static_cast<double>(last_frame_ns - listening_ns) / 1e6, events.size());
}

TEST(ClientResume, OffByDefaultALostConnectionStaysClosed) {
  RestartableDaemon daemon;
  std::string why;
  if (!daemon.start(why)) GTEST_SKIP() << why;
  Expected<Client> client = Client::connect(daemon.endpoint());
  ASSERT_TRUE(client && client->hello("no-resume"));
  daemon.kill();
  ASSERT_TRUE(daemon.start(why)) << why;
  Expected<uint64_t> pong = client->ping(1);
  ASSERT_FALSE(pong);
  EXPECT_EQ(pong.error().kind, ErrorKind::Closed);
  EXPECT_FALSE(client->is_open());
}

}  // namespace
}  // namespace envmapd
