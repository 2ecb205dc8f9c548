// Uploaded meshes, named by generational ids (protocol MeshId): a slot index plus the slot's
// generation when the mesh was stored. Releasing a mesh advances its slot's generation, so an old id
// fails cleanly (StaleMeshId) instead of naming the slot's next occupant.
//
// Ownership (SPEC.md §10): a mesh belongs to the connection that uploaded it. Only that connection
// may release it or mark it persistent (keep_mesh), and it is released when that connection closes
// unless it was marked persistent. Any connection may select it (the scene is shared). Bounded by a
// daemon-wide count, and by a count and a byte total per peer (the uid of a Unix peer), so one local
// user cannot take every slot. Meshes are held by shared_ptr: a select_scene in flight on the GL
// thread keeps its mesh alive even if it is released meanwhile. Event-loop thread only.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "geometry/mesh.h"
#include "protocol/errors.h"
#include "protocol/types.h"
#include "server/memory_budget.h"
#include "server/peer.h"

namespace envmap::server {

// The bytes a mesh holds (positions, normals, indices): what the budget and the per-peer total count.
uint64_t mesh_bytes(const Mesh& mesh);

class MeshTable {
 public:
  struct Limits {
    size_t max_meshes = 16;  // daemon-wide
    size_t max_meshes_per_peer = 8;
    uint64_t max_bytes_per_peer = uint64_t{128} << 20;
  };
  explicit MeshTable(Limits limits) : limits_(limits) {}

  // Why a mesh of `bytes` from `peer` cannot be stored now, or nothing when it can.
  enum class Refusal { None, NoSlot, PeerCount, PeerBytes };
  Refusal admits(PeerKey peer, uint64_t bytes) const;
  // Stores the mesh for `owner` (of `peer`), paid for by `memory`; nothing when admits() refuses.
  std::optional<protocol::MeshId> add(std::shared_ptr<const Mesh> mesh, ClientId owner, PeerKey peer,
                                      Reservation memory);
  // UnknownMeshId or StaleMeshId when the id names no live mesh.
  std::optional<protocol::ErrorCode> check(protocol::MeshId id) const;
  std::shared_ptr<const Mesh> get(protocol::MeshId id) const;  // null where check() fails
  bool owned_by(protocol::MeshId id, ClientId client) const;   // false where check() fails
  bool release(protocol::MeshId id);
  bool make_persistent(protocol::MeshId id);
  bool is_persistent(protocol::MeshId id) const;  // false where check() fails
  // Start-up (state_store.h): a mesh kept with keep_mesh before the restart, back under its old id
  // (so that the id its owner kept still names it), persistent and owned by no connection. False when
  // the slot is taken, the id is null or too large, or the limits refuse it.
  bool restore(protocol::MeshId id, std::shared_ptr<const Mesh> mesh, PeerKey peer, Reservation memory);
  // The connection closed: its meshes go, except the persistent ones. Returns how many went.
  size_t release_owned_by(ClientId client);

  size_t live() const;
  size_t owned_by(ClientId client) const;
  size_t live_of(PeerKey peer) const;
  uint64_t bytes_of(PeerKey peer) const;
  const Limits& limits() const { return limits_; }

 private:
  struct Slot {
    std::shared_ptr<const Mesh> mesh;
    uint32_t generation = 0;  // of the live mesh, or of the last one; never 0 once used
    bool live = false;
    bool persistent = false;
    ClientId owner = 0;
    PeerKey peer;
    uint64_t bytes = 0;
    Reservation memory;
  };
  void free_slot(Slot& s);
  Limits limits_;
  std::vector<Slot> slots_;
};

}  // namespace envmap::server
