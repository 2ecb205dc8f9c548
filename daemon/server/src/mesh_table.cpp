#include "server/mesh_table.h"

#include <algorithm>

namespace envmap::server {

std::optional<protocol::MeshId> MeshTable::add(Mesh mesh) {
  size_t index = slots_.size();
  for (size_t i = 0; i < slots_.size(); ++i)
    if (!slots_[i].live) {
      index = i;
      break;
    }
  if (index == slots_.size()) {
    if (slots_.size() >= max_meshes_) return std::nullopt;
    slots_.emplace_back();
  }
  Slot& s = slots_[index];
  s.mesh = std::move(mesh);
  s.live = true;
  if (++s.generation == 0) s.generation = 1;  // 0 means "no mesh" on the wire
  return protocol::MeshId{static_cast<uint32_t>(index), s.generation};
}

std::optional<protocol::ErrorCode> MeshTable::check(protocol::MeshId id) const {
  if (id.is_null() || id.index >= slots_.size()) return protocol::ErrorCode::UnknownMeshId;
  const Slot& s = slots_[id.index];
  if (!s.live || s.generation != id.generation)
    return s.generation == 0 ? protocol::ErrorCode::UnknownMeshId : protocol::ErrorCode::StaleMeshId;
  return std::nullopt;
}

const Mesh* MeshTable::get(protocol::MeshId id) const { return check(id) ? nullptr : &slots_[id.index].mesh; }

bool MeshTable::release(protocol::MeshId id) {
  if (check(id)) return false;
  Slot& s = slots_[id.index];
  s.live = false;
  s.mesh = Mesh{};  // give the memory back now
  return true;
}

size_t MeshTable::live() const {
  return static_cast<size_t>(std::count_if(slots_.begin(), slots_.end(), [](const Slot& s) { return s.live; }));
}

}  // namespace envmap::server
