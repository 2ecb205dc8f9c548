#include "server/render_scheduler.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace envmap::server {
namespace {

using Sched = RenderScheduler<std::string>;

TEST(RenderScheduler, ANewerRenderSupersedesThePendingOne) {
  Sched s;
  EXPECT_FALSE(s.submit(1, "pose-a"));
  std::optional<std::string> old = s.submit(1, "pose-b");
  ASSERT_TRUE(old);
  EXPECT_EQ(*old, "pose-a");
  EXPECT_EQ(s.pending(), 1u);
  EXPECT_EQ(s.superseded_total(), 1u);
  auto next = s.pop_next();
  ASSERT_TRUE(next);
  EXPECT_EQ(next->first, 1u);
  EXPECT_EQ(next->second, "pose-b");
  EXPECT_TRUE(s.empty());
}

TEST(RenderScheduler, ServesClientsRoundRobinHoweverFastOneSubmits) {
  Sched s;
  s.submit(1, "1a");
  s.submit(2, "2a");
  s.submit(3, "3a");
  // Client 1 floods: it keeps its one place and its newest pose.
  for (int i = 0; i < 50; ++i) s.submit(1, "1-" + std::to_string(i));
  std::vector<ClientId> order;
  while (auto n = s.pop_next()) {
    order.push_back(n->first);
    if (order.size() == 1) {
      EXPECT_EQ(n->second, "1-49");
      s.submit(1, "1b");  // served, submits again: to the back
    }
  }
  EXPECT_EQ(order, (std::vector<ClientId>{1, 2, 3, 1}));
}

TEST(RenderScheduler, SkipsClientsThatAreNotReadyWithoutLosingTheirTurn) {
  Sched s;
  s.submit(1, "slow");
  s.submit(2, "fast");
  std::set<ClientId> busy{1};
  auto ready = [&](ClientId c) { return busy.count(c) == 0; };
  auto n = s.pop_next(ready);
  ASSERT_TRUE(n);
  EXPECT_EQ(n->first, 2u);
  EXPECT_FALSE(s.pop_next(ready));  // only the busy one is left
  s.submit(1, "slow-newer");        // still supersedable while it waits
  busy.clear();
  n = s.pop_next(ready);
  ASSERT_TRUE(n);
  EXPECT_EQ(n->second, "slow-newer");
}

TEST(RenderScheduler, CancelDropsADisconnectedClientsJob) {
  Sched s;
  s.submit(1, "a");
  s.submit(2, "b");
  EXPECT_EQ(s.cancel(1), std::optional<std::string>("a"));
  EXPECT_FALSE(s.cancel(1));
  EXPECT_FALSE(s.has_pending(1));
  std::vector<ClientId> drained;
  s.drain([&](ClientId c, std::string) { drained.push_back(c); });
  EXPECT_EQ(drained, (std::vector<ClientId>{2}));
}

}  // namespace
}  // namespace envmap::server
