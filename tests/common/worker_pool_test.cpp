#include "common/worker_pool.h"

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace envmap {
namespace {

TEST(WorkerPool, RunsEveryTaskExactlyOnceOverManyRuns) {
  WorkerPool pool(3);
  EXPECT_EQ(pool.threads(), 3u);
  for (size_t tasks : {0u, 1u, 2u, 7u, 64u, 1000u}) {
    for (int run = 0; run < 20; ++run) {
      std::vector<std::atomic<int>> hits(tasks);
      pool.run(tasks, [&](size_t k) { hits[k].fetch_add(1); });
      for (size_t k = 0; k < tasks; ++k) ASSERT_EQ(hits[k].load(), 1) << "task " << k << " of " << tasks;
    }
  }
}

TEST(WorkerPool, OneThreadRunsOnTheCallerInOrder) {
  WorkerPool pool(1);
  EXPECT_EQ(pool.threads(), 1u);
  std::vector<size_t> order;
  pool.run(5, [&](size_t k) { order.push_back(k); });
  EXPECT_EQ(order, (std::vector<size_t>{0, 1, 2, 3, 4}));
}

// envmapd takes SIGTERM through a signalfd: a worker that did not block it would be killed by it.
TEST(WorkerPool, WorkersBlockEverySignal) {
  WorkerPool pool(3);
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<int> worker_tasks{0}, unblocked{0};
  // The caller's tasks wait for a worker to take one, so that a worker surely runs some.
  pool.run(16, [&](size_t) {
    if (std::this_thread::get_id() == caller) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (worker_tasks == 0 && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      return;
    }
    sigset_t mask;
    pthread_sigmask(SIG_BLOCK, nullptr, &mask);
    if (!sigismember(&mask, SIGTERM) || !sigismember(&mask, SIGINT) || !sigismember(&mask, SIGHUP)) ++unblocked;
    ++worker_tasks;
  });
  ASSERT_GT(worker_tasks.load(), 0) << "no task ever ran on a worker";
  EXPECT_EQ(unblocked.load(), 0);
  sigset_t mine;
  pthread_sigmask(SIG_BLOCK, nullptr, &mine);
  EXPECT_FALSE(sigismember(&mine, SIGTERM)) << "the creating thread's mask must be restored";
}

TEST(WorkerPool, ZeroMeansOnePerHardwareThread) {
  WorkerPool pool(0);
  EXPECT_EQ(pool.threads(), std::max(1u, std::thread::hardware_concurrency()));
  std::atomic<size_t> sum{0};
  pool.run(100, [&](size_t k) { sum += k; });
  EXPECT_EQ(sum.load(), 4950u);
}

}  // namespace
}  // namespace envmap
