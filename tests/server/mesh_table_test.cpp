// MeshTable: generational ids, ownership by connection, persistence, and the per-peer limits.
#include "server/mesh_table.h"

#include <gtest/gtest.h>

#include "geometry/mesh_builtin.h"

namespace envmap::server {
namespace {

std::shared_ptr<const Mesh> small_mesh() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  m.indices = {0, 1, 2};
  return std::make_shared<const Mesh>(std::move(m));
}

constexpr PeerKey kAlice{.tcp = false, .uid = 1000};
constexpr PeerKey kBob{.tcp = false, .uid = 1001};

TEST(MeshTable, AMeshBelongsToItsConnection) {
  MeshTable table({});
  const auto id = table.add(small_mesh(), /*owner=*/7, kAlice, {});
  ASSERT_TRUE(id.has_value());
  EXPECT_TRUE(table.owned_by(*id, 7));
  EXPECT_FALSE(table.owned_by(*id, 8));
  EXPECT_NE(table.get(*id), nullptr) << "anyone may select it";
  EXPECT_EQ(table.release_owned_by(8), 0u);
  EXPECT_EQ(table.release_owned_by(7), 1u) << "the owner's disconnect releases it";
  EXPECT_EQ(table.check(*id), protocol::ErrorCode::StaleMeshId);
}

TEST(MeshTable, PersistentMeshesOutliveTheirConnection) {
  MeshTable table({});
  const auto id = table.add(small_mesh(), 7, kAlice, {});
  ASSERT_TRUE(table.make_persistent(*id));
  EXPECT_EQ(table.release_owned_by(7), 0u);
  EXPECT_FALSE(table.check(*id).has_value());
  EXPECT_TRUE(table.release(*id)) << "released explicitly, it goes";
}

TEST(MeshTable, PerPeerCountAndBytesProtectOtherPeers) {
  const uint64_t one = mesh_bytes(*small_mesh());
  MeshTable table({.max_meshes = 16, .max_meshes_per_peer = 2, .max_bytes_per_peer = 3 * one});
  EXPECT_TRUE(table.add(small_mesh(), 1, kAlice, {}).has_value());
  EXPECT_TRUE(table.add(small_mesh(), 2, kAlice, {}).has_value());
  EXPECT_EQ(table.admits(kAlice, one), MeshTable::Refusal::PeerCount);
  EXPECT_FALSE(table.add(small_mesh(), 3, kAlice, {}).has_value());
  EXPECT_EQ(table.admits(kBob, one), MeshTable::Refusal::None) << "another uid has its own share";
  EXPECT_EQ(table.admits(kBob, 4 * one), MeshTable::Refusal::PeerBytes);
  EXPECT_EQ(table.live_of(kAlice), 2u);
  EXPECT_EQ(table.bytes_of(kAlice), 2 * one);
}

TEST(MeshTable, TheDaemonWideCountStillHolds) {
  MeshTable table({.max_meshes = 2, .max_meshes_per_peer = 8, .max_bytes_per_peer = uint64_t{1} << 30});
  EXPECT_TRUE(table.add(small_mesh(), 1, kAlice, {}).has_value());
  EXPECT_TRUE(table.add(small_mesh(), 2, kBob, {}).has_value());
  EXPECT_EQ(table.admits(PeerKey{.tcp = true}, 1), MeshTable::Refusal::NoSlot);
}

TEST(MeshTable, ReleasingGivesTheBudgetBack) {
  MemoryBudget budget(1 << 20);
  MeshTable table({});
  const auto id = table.add(small_mesh(), 1, kAlice, budget.try_reserve(MemoryUse::Meshes, 1000));
  EXPECT_EQ(budget.snapshot().of(MemoryUse::Meshes), 1000u);
  table.release(*id);
  EXPECT_EQ(budget.snapshot().of(MemoryUse::Meshes), 0u);
}

}  // namespace
}  // namespace envmap::server
