// What the daemon's parts tell the saved state (state_store.h) when the picture changes, and how a
// saved record becomes requests again. Each recorder is called where the change is applied: the
// scene and the environment on the GL thread right after it applied them (so the record keeps the
// GL thread's order), the pose and the kept meshes on the event loop.
//
// The rules that keep the record equal to what is shown:
//  * select_scene with the built-in room re-captures the room's faces, so it drops a recorded
//    environment; without a room the environment stays (it is what the mirror reflects).
//  * Restoring applies the scene first, then the environment: the same picture either order made.
//  * SIGHUP applies the configuration's [scene] and [scene.pose]: the recorded scene, environment and
//    pose are dropped (kept meshes stay: they belong to their uploader, not to the configuration).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "geometry/mesh.h"
#include "protocol/messages.h"
#include "server/memory_budget.h"
#include "server/state_format.h"
#include "server/state_store.h"

namespace envmap::server {

// select_scene as its wire body (at the protocol's newest version).
WireRequest wire_request_of(const protocol::SelectScene& request);
// An upload's body, kept for the state and paid for from the budget (MemoryUse::Scene) while it is.
WireRequest kept_upload(std::vector<uint8_t> body, uint32_t version, MemoryBudget& budget);

// `mirror`: the scene's mesh after the select (kept only when the request names an uploaded mesh),
// shared with the scene so that the record costs no second copy.
void record_scene(StateStore* store, const protocol::SelectScene& request, std::shared_ptr<const Mesh> mirror);
void record_environment(StateStore* store, WireRequest upload);
void record_configured_scene(StateStore* store);
void record_pose(StateStore* store, uint32_t pose_index);
void record_scene_index(StateStore* store, uint32_t scene_index);
void record_kept_mesh(StateStore* store, KeptMeshRecord mesh);
void record_released_mesh(StateStore* store, protocol::MeshId id);

// A saved request decoded as a client's would be, against the daemon's limits now; why not otherwise.
Result<protocol::SelectScene> saved_scene(const WireRequest& saved, const protocol::Limits& limits);
Result<protocol::UploadEnvironment> saved_environment(const WireRequest& saved, const protocol::Limits& limits);

}  // namespace envmap::server
