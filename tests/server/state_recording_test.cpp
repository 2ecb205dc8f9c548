// The recorders' rules (state_recording.h): a built-in room drops a saved environment, a roomless
// scene keeps it, SIGHUP's return to the configuration drops the scene, environment and pose but
// keeps kept meshes; a saved select_scene decodes back to the request; MeshTable gives a kept mesh
// back its old id.
#include "server/state_recording.h"

#include <gtest/gtest.h>

#include "server/mesh_table.h"
#include "temp_dir.h"

namespace envmap::server {
namespace {

std::shared_ptr<const Mesh> triangle() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  m.indices = {0, 1, 2};
  return std::make_shared<const Mesh>(std::move(m));
}

class Recording : public ::testing::Test {
 protected:
  StateRecord current() {
    // The store's record as written: flushed, then read back as a restart would.
    EXPECT_TRUE(store_.flush(std::chrono::seconds(10)));
    StateStore again(options(), budget_);
    return again.load().value_or(StateRecord{});
  }
  StateStore::Options options() const {
    StateStore::Options o;
    o.directory = dir_.path();
    o.coalesce = std::chrono::milliseconds(1);
    return o;
  }
  envmap::test::TempDir dir_;
  MemoryBudget budget_{uint64_t{64} << 20};
  StateStore store_{options(), budget_};
  void SetUp() override { store_.start(); }
};

TEST_F(Recording, ABuiltInRoomDropsTheSavedEnvironmentARoomlessSceneKeepsIt) {
  record_environment(&store_, kept_upload(std::vector<uint8_t>(64, 7), 2, budget_));
  protocol::SelectScene roomless;
  roomless.room = protocol::RoomKind::None;
  record_scene(&store_, roomless, nullptr);
  EXPECT_TRUE(current().environment.has_value()) << "the mirror reflects the uploaded environment still";
  record_scene(&store_, protocol::SelectScene{}, nullptr);
  StateRecord r = current();
  EXPECT_TRUE(r.scene.has_value());
  EXPECT_FALSE(r.environment.has_value()) << "the room's faces were captured again";
}

TEST_F(Recording, SighupReturnsToTheConfigurationButKeepsKeptMeshes) {
  record_scene(&store_, protocol::SelectScene{}, nullptr);
  record_environment(&store_, kept_upload(std::vector<uint8_t>(64, 7), 2, budget_));
  record_pose(&store_, 2);
  record_kept_mesh(&store_, KeptMeshRecord{.id = {1, 3}, .uid = 0, .tcp = false, .mesh = triangle()});
  record_configured_scene(&store_);
  StateRecord r = current();
  EXPECT_FALSE(r.scene || r.environment);
  EXPECT_EQ(r.pose_index, 0u);
  ASSERT_EQ(r.kept_meshes.size(), 1u);
  record_released_mesh(&store_, {1, 3});
  EXPECT_TRUE(current().kept_meshes.empty());
}

TEST_F(Recording, ASavedSelectSceneDecodesToTheSameRequest) {
  protocol::SelectScene request;
  request.object =
      protocol::TorusParams{.major_radius = 1.0f, .minor_radius = 0.25f, .major_segments = 24, .minor_segments = 12};
  request.room_half_size = 3.5f;
  Result<protocol::SelectScene> back = saved_scene(wire_request_of(request), protocol::Limits{});
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back.value(), request);
  // Another record's bytes in its place are refused, not misread.
  EXPECT_FALSE(saved_environment(wire_request_of(request), protocol::Limits{}));
}

TEST(MeshTableRestore, AKeptMeshComesBackUnderItsOldId) {
  MeshTable table({});
  const PeerKey root{};
  ASSERT_TRUE(table.restore({3, 9}, triangle(), root, {}));
  EXPECT_FALSE(table.check({3, 9}).has_value());
  EXPECT_TRUE(table.is_persistent({3, 9}));
  EXPECT_EQ(table.release_owned_by(1), 0u) << "owned by no connection";
  EXPECT_FALSE(table.restore({3, 9}, triangle(), root, {})) << "the slot is taken";
  EXPECT_FALSE(table.restore({0, 0}, triangle(), root, {})) << "a null id";
  EXPECT_FALSE(table.restore({100, 1}, triangle(), root, {})) << "past max_meshes";
  const auto fresh = table.add(triangle(), 5, root, {});
  ASSERT_TRUE(fresh);
  EXPECT_NE(fresh->index, 3u) << "a new mesh takes another slot";
}

}  // namespace
}  // namespace envmap::server
