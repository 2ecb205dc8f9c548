// The work queue without GL (no start_gl): the accounting of a connection's jobs, render
// submission (one pending per connection, the newest wins, the old one answered superseded), and
// the progress check that decides whether the watchdog is fed.
#include "server/work_queue.h"

#include <gtest/gtest.h>

#include <thread>

#include "protocol/codec.h"
#include "server_test_support.h"

namespace envmap::server {
namespace {

using namespace std::chrono_literals;
using protocol::ErrorCode;

class WorkQueueTest : public ::testing::Test {
 protected:
  WorkQueueTest() {
    config_.max_output_bytes = config_.limits.max_frame_bytes;
    Result<EventLoop> loop = EventLoop::create();
    Result<std::unique_ptr<LoopMailbox>> mailbox = LoopMailbox::create();
    if (!loop || !mailbox) std::abort();
    loop_.emplace(std::move(loop.value()));
    mailbox_ = std::move(mailbox.value());
    transport_.emplace(config_, *loop_, stats_);
  }

  // A connection the transport does not own: replies go to its socket, find() does not know it.
  Session make_session(UniqueFd& peer_end, ClientId id = 1) {
    UniqueFd ours;
    testing::socket_pair(ours, peer_end);
    Session s(id, std::move(ours), true, PeerKey{}, config_.limits, config_.max_output_bytes);
    s.hello_done = true;
    s.version = 2;
    return s;
  }

  ServerConfig config_;
  MemoryBudget budget_{64 << 20};
  protocol::StatsReply stats_;
  std::optional<EventLoop> loop_;
  std::unique_ptr<LoopMailbox> mailbox_;
  std::optional<Transport> transport_;
};

TEST_F(WorkQueueTest, AConnectionsJobMakesItWaitAndIsCountedUntilFinished) {
  WorkQueue work(config_, budget_, *mailbox_, *transport_, stats_);
  EXPECT_FALSE(work.has_gl_worker());
  UniqueFd peer;
  Session s = make_session(peer);
  std::shared_ptr<CancelToken> token = work.start_job(s);
  EXPECT_TRUE(s.awaiting_job);
  EXPECT_EQ(s.jobs.size(), 1u);
  EXPECT_EQ(work.jobs_in_flight(), 1u);
  EXPECT_FALSE(work.idle());

  work.forget(s);  // the connection closes: its job is told to stop
  EXPECT_TRUE(token->stop_requested());
  work.finish_job(s.id, token);
  EXPECT_EQ(work.jobs_in_flight(), 0u);
  EXPECT_EQ(work.jobs_cancelled(), 1u);
  EXPECT_TRUE(work.idle());
}

TEST_F(WorkQueueTest, ANewerRenderSupersedesThePendingOneWhicheverThreadItIsFor) {
  WorkQueue work(config_, budget_, *mailbox_, *transport_, stats_);
  UniqueFd peer;
  Session s = make_session(peer);
  protocol::Render gl_render;
  gl_render.mode = protocol::RenderMode::CubemapPixel;
  protocol::Render trace = gl_render;
  trace.mode = protocol::RenderMode::Raytrace;

  work.submit_render(s, 10, gl_render);
  EXPECT_TRUE(work.has_pending_render(s.id));
  work.submit_render(s, 11, trace);  // for the other thread: still one pending in all
  EXPECT_EQ(stats_.frames_superseded, 1u);

  protocol::FrameReader reader;
  std::vector<uint8_t> buffer(1 << 16);
  std::vector<UniqueFd> fds;
  const ReadResult r = read_with_fds(peer.get(), buffer, fds);
  ASSERT_EQ(r.status, IoStatus::Ok);
  reader.feed(std::span<const uint8_t>(buffer.data(), r.bytes));
  protocol::ReadStep step = reader.next();
  auto* frame = std::get_if<protocol::Frame>(&step);
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->header.request_id, 10u);
  protocol::DecodeResult<protocol::Reply> reply = protocol::decode_reply(*frame);
  ASSERT_TRUE(reply);
  auto* error = std::get_if<protocol::ErrorReply>(&reply.value());
  ASSERT_NE(error, nullptr);
  EXPECT_EQ(error->code, ErrorCode::Superseded);

  EXPECT_FALSE(work.idle());
  work.forget(s);
  EXPECT_FALSE(work.has_pending_render(s.id));
  EXPECT_TRUE(work.idle());
}

TEST_F(WorkQueueTest, AJobWithoutProgressPastTheHangTimeoutStopsTheWatchdogUntilItEnds) {
  config_.hang_timeout = 50ms;
  WorkQueue work(config_, budget_, *mailbox_, *transport_, stats_);
  EXPECT_TRUE(work.workers_progressing(true));
  std::atomic<bool> release{false};
  work.decode_thread().post([&] {
    while (!release) std::this_thread::sleep_for(1ms);  // a hung call: no token, no polls
  });
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  bool stalled = false;
  while (!stalled && std::chrono::steady_clock::now() < deadline) {
    stalled = !work.workers_progressing(false);
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(stalled);
  release = true;
  bool recovered = false;
  while (!recovered && std::chrono::steady_clock::now() < deadline) {
    recovered = work.workers_progressing(false);
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(recovered);
}

}  // namespace
}  // namespace envmap::server
