#include "geometry/worker_pool.h"

#include <atomic>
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

TEST(WorkerPool, ZeroMeansOnePerHardwareThread) {
  WorkerPool pool(0);
  EXPECT_GE(pool.threads(), 1u);
  std::atomic<size_t> sum{0};
  pool.run(100, [&](size_t k) { sum += k; });
  EXPECT_EQ(sum.load(), 4950u);
}

}  // namespace
}  // namespace envmap
