// JobThread and LoopMailbox: jobs run in order on their own thread, results come back on the loop's
// thread, a job that polls its token counts as progressing and one that does not as stalled.
#include "server/job_thread.h"

#include <gtest/gtest.h>
#include <poll.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

namespace envmap::server {
namespace {

using namespace std::chrono_literals;

TEST(JobThread, RunsJobsInOrderOffTheCallersThread) {
  JobThread worker("test-worker");
  std::vector<int> order;
  std::thread::id ran_on;
  for (int i = 0; i < 5; ++i) worker.post([&order, i] { order.push_back(i); });
  worker.run_and_wait([&] { ran_on = std::this_thread::get_id(); });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_NE(ran_on, std::this_thread::get_id());
}

TEST(JobThread, DestructionDropsJobsNotStarted) {
  std::atomic<int> ran{0};
  std::atomic<bool> started{false};
  std::atomic<bool> release{false};
  std::thread releaser;
  {
    JobThread worker("test-worker");
    worker.post([&] {
      started = true;
      while (!release.load()) std::this_thread::sleep_for(1ms);
      ++ran;
    });
    for (int i = 0; i < 10; ++i) worker.post([&] { ++ran; });
    while (!started) std::this_thread::sleep_for(1ms);
    // Released while ~JobThread waits for the running job; the ten waiting are dropped meanwhile.
    releaser = std::thread([&] {
      std::this_thread::sleep_for(20ms);
      release = true;
    });
  }
  releaser.join();
  EXPECT_EQ(ran.load(), 1);
}

TEST(JobThread, AJobThatPollsIsNotStalled) {
  JobThread worker("test-worker");
  EXPECT_EQ(worker.stalled_for(JobThread::Clock::now()), JobThread::Clock::duration::zero()) << "idle is not stalled";
  auto token = std::make_shared<CancelToken>();
  std::atomic<bool> started{false};
  worker.post(
      [&, token] {
        started = true;
        while (!token->stop_requested()) std::this_thread::sleep_for(1ms);
      },
      token);
  while (!started) std::this_thread::sleep_for(1ms);
  // Polling: each look finds new polls, so the stall never accumulates. (Waiting for the polls, not
  // for a time: on a loaded machine the job may not run at all for a while.)
  worker.stalled_for(JobThread::Clock::now());
  const uint64_t seen = token->polls();
  while (token->polls() < seen + 2) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(worker.stalled_for(JobThread::Clock::now() + 5s), JobThread::Clock::duration::zero())
      << "new polls since the last look: no stall, however long ago that look was";
  token->request_stop();
  worker.run_and_wait([] {});
  // run_and_wait returns when its job has run; the thread marks itself idle just after (bounded wait).
  for (int i = 0; i < 5000 && worker.busy(); ++i) std::this_thread::sleep_for(1ms);
  EXPECT_FALSE(worker.busy());
}

TEST(JobThread, ASilentJobIsReportedStalled) {
  JobThread worker("test-worker");
  std::atomic<bool> release{false};
  std::atomic<bool> started{false};
  worker.post([&] {
    started = true;
    while (!release.load()) std::this_thread::sleep_for(1ms);
  });
  while (!started) std::this_thread::sleep_for(1ms);
  const auto t0 = JobThread::Clock::now();
  worker.stalled_for(t0);
  EXPECT_GE(worker.stalled_for(t0 + 5s), 5s) << "no token, no polls: the same job, unchanged, for 5 s";
  release = true;
}

// The idle work (the GL thread's reading of frames left in readback) runs once the thread runs out
// of jobs after at least one ran: not between jobs already queued, not again while nothing new came,
// and while it runs the thread is busy.
TEST(JobThread, IdleWorkRunsWhenTheQueueRunsDryAfterAJob) {
  JobThread worker("test-worker");
  std::vector<std::string> trace;  // written on the worker; read here only while it spins below
  std::atomic<int> idle_runs{0};
  std::atomic<bool> idle_running{false};
  std::atomic<bool> release{false};
  worker.set_idle_work([&] {
    trace.push_back("idle");
    ++idle_runs;
    idle_running = true;
    while (!release.load()) std::this_thread::sleep_for(1ms);
    idle_running = false;
  });
  std::this_thread::sleep_for(10ms);
  EXPECT_EQ(idle_runs.load(), 0) << "no idle work before any job";
  std::atomic<bool> go{false};
  worker.post([&] {
    while (!go.load()) std::this_thread::sleep_for(1ms);
    trace.push_back("a");
  });
  worker.post([&] { trace.push_back("b"); });
  go = true;
  while (!idle_running.load()) std::this_thread::sleep_for(1ms);
  EXPECT_TRUE(worker.busy()) << "the idle work counts as a job";
  EXPECT_EQ(trace, (std::vector<std::string>{"a", "b", "idle"})) << "not between jobs already queued";
  release = true;
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(idle_runs.load(), 1) << "not again while no job came";
  worker.set_idle_work([&] { ++idle_runs; });
  worker.post([] {});
  for (int i = 0; i < 5000 && idle_runs.load() < 2; ++i) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(idle_runs.load(), 2) << "again after the next job";
}

TEST(LoopMailbox, CallbacksPostedFromWorkersRunWhenTheLoopDrains) {
  auto mailbox = LoopMailbox::create();
  ASSERT_TRUE(mailbox.ok());
  JobThread worker("test-worker");
  std::vector<int> got;
  for (int i = 0; i < 3; ++i) worker.post([&, i] { mailbox.value()->post([&got, i] { got.push_back(i); }); });
  worker.run_and_wait([] {});
  pollfd p{mailbox.value()->fd(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1) << "the eventfd wakes the loop";
  EXPECT_TRUE(got.empty()) << "nothing runs until the loop drains";
  mailbox.value()->drain();
  EXPECT_EQ(got, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(::poll(&p, 1, 0), 0) << "drained: the eventfd is quiet again";
}

}  // namespace
}  // namespace envmap::server
