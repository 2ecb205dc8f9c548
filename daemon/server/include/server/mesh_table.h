// Uploaded meshes, named by generational ids (protocol MeshId): a slot index plus the slot's
// generation when the mesh was stored. Releasing a mesh advances its slot's generation, so an old id
// fails cleanly (StaleMeshId) instead of naming the slot's next occupant. Bounded by a count.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "geometry/mesh.h"
#include "protocol/errors.h"
#include "protocol/types.h"

namespace envmap::server {

class MeshTable {
 public:
  explicit MeshTable(size_t max_meshes) : max_meshes_(max_meshes) {}

  // Busy when every slot is taken.
  std::optional<protocol::MeshId> add(Mesh mesh);
  // UnknownMeshId or StaleMeshId when the id names no live mesh.
  std::optional<protocol::ErrorCode> check(protocol::MeshId id) const;
  const Mesh* get(protocol::MeshId id) const;  // nullptr where check() fails
  bool release(protocol::MeshId id);
  size_t live() const;

 private:
  struct Slot {
    Mesh mesh;
    uint32_t generation = 0;  // of the live mesh, or of the last one; never 0 once used
    bool live = false;
  };
  size_t max_meshes_;
  std::vector<Slot> slots_;
};

}  // namespace envmap::server
