// MemoryBudget: reservations fit or are refused whole, move with their work, and give back exactly
// what they took; the counts stay right when threads reserve and release at once.
#include "server/memory_budget.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace envmap::server {
namespace {

TEST(MemoryBudget, ReservesWhatFitsAndRefusesTheRest) {
  MemoryBudget budget(1000);
  Reservation a = budget.try_reserve(MemoryUse::Meshes, 600);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.bytes(), 600u);
  EXPECT_TRUE(budget.try_reserve(MemoryUse::Work, 401).empty()) << "600 + 401 > 1000";
  Reservation b = budget.try_reserve(MemoryUse::Work, 400);
  ASSERT_FALSE(b.empty()) << "600 + 400 == 1000 fits exactly";
  const MemoryBudget::Snapshot s = budget.snapshot();
  EXPECT_EQ(s.used, 1000u);
  EXPECT_EQ(s.of(MemoryUse::Meshes), 600u);
  EXPECT_EQ(s.of(MemoryUse::Work), 400u);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_EQ(budget.available(), 0u);
}

TEST(MemoryBudget, HostileSizesCannotWrap) {
  MemoryBudget budget(1000);
  Reservation a = budget.try_reserve(MemoryUse::Input, 10);
  EXPECT_TRUE(budget.try_reserve(MemoryUse::Input, ~uint64_t{0}).empty());
  EXPECT_TRUE(budget.try_reserve(MemoryUse::Input, ~uint64_t{0} - 5).empty());
  EXPECT_EQ(budget.snapshot().used, 10u);
}

TEST(MemoryBudget, ReleaseOnDestructionAndMove) {
  MemoryBudget budget(1000);
  {
    Reservation a = budget.try_reserve(MemoryUse::Output, 300);
    Reservation b = std::move(a);
    EXPECT_TRUE(a.empty());  // NOLINT(bugprone-use-after-move): the moved-from state is the point
    EXPECT_EQ(budget.snapshot().used, 300u) << "a move transfers, it does not double";
    Reservation c = budget.try_reserve(MemoryUse::Output, 100);
    c = std::move(b);  // c's 100 go back, b's 300 come over
    EXPECT_EQ(budget.snapshot().used, 300u);
  }
  EXPECT_EQ(budget.snapshot().used, 0u);
  EXPECT_EQ(budget.snapshot().peak, 400u);
}

TEST(MemoryBudget, ResizeGrowsOnlyWithinTheBudgetAndAnywayAlways) {
  MemoryBudget budget(1000);
  Reservation a = budget.try_reserve(MemoryUse::Scene, 100);
  EXPECT_TRUE(a.resize(900));
  EXPECT_FALSE(a.resize(1001));
  EXPECT_EQ(a.bytes(), 900u) << "a refused resize changes nothing";
  EXPECT_TRUE(a.resize(50));
  EXPECT_EQ(budget.snapshot().used, 50u);
  Reservation b = budget.reserve_anyway(MemoryUse::Scene, 2000);  // memory that exists already
  EXPECT_EQ(budget.snapshot().used, 2050u);
  EXPECT_EQ(budget.available(), 0u);
  EXPECT_TRUE(budget.try_reserve(MemoryUse::Work, 1).empty()) << "over the budget, nothing new fits";
  b.resize_anyway(10);
  EXPECT_EQ(budget.snapshot().used, 60u);
}

TEST(MemoryBudget, ThreadsReserveAndReleaseConsistently) {
  MemoryBudget budget(1 << 20);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 20000; ++i) {
        Reservation r = budget.try_reserve(MemoryUse::Work, 100);
        if (!r.empty()) r.resize(200);
      }
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(budget.snapshot().used, 0u);
  EXPECT_LE(budget.snapshot().peak, uint64_t{1} << 20);
}

TEST(MemoryBudget, RefusalNamesWhatAndHowMuch) {
  MemoryBudget budget(uint64_t{512} << 20);
  const std::string text = budget.refusal("this render", uint64_t{600} << 20);
  EXPECT_NE(text.find("600.0 MiB"), std::string::npos) << text;
  EXPECT_NE(text.find("this render"), std::string::npos) << text;
  EXPECT_NE(text.find("512.0 MiB"), std::string::npos) << text;
}

}  // namespace
}  // namespace envmap::server
