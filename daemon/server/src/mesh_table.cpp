#include "server/mesh_table.h"

#include <algorithm>

namespace envmap::server {

uint64_t mesh_bytes(const Mesh& mesh) {
  return uint64_t{mesh.positions.size()} * sizeof(glm::vec3) + uint64_t{mesh.normals.size()} * sizeof(glm::vec3) +
         uint64_t{mesh.indices.size()} * sizeof(uint32_t);
}

MeshTable::Refusal MeshTable::admits(PeerKey peer, uint64_t bytes) const {
  if (live_of(peer) >= limits_.max_meshes_per_peer) return Refusal::PeerCount;
  const uint64_t held = bytes_of(peer);
  if (bytes > limits_.max_bytes_per_peer || held > limits_.max_bytes_per_peer - bytes) return Refusal::PeerBytes;
  if (live() >= limits_.max_meshes) return Refusal::NoSlot;
  return Refusal::None;
}

std::optional<protocol::MeshId> MeshTable::add(std::shared_ptr<const Mesh> mesh, ClientId owner, PeerKey peer,
                                               Reservation memory) {
  const uint64_t bytes = mesh_bytes(*mesh);
  if (admits(peer, bytes) != Refusal::None) return std::nullopt;
  size_t index = slots_.size();
  for (size_t i = 0; i < slots_.size(); ++i)
    if (!slots_[i].live) {
      index = i;
      break;
    }
  if (index == slots_.size()) slots_.emplace_back();
  Slot& s = slots_[index];
  s.mesh = std::move(mesh);
  s.live = true;
  s.persistent = false;
  s.owner = owner;
  s.peer = peer;
  s.bytes = bytes;
  s.memory = std::move(memory);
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

std::shared_ptr<const Mesh> MeshTable::get(protocol::MeshId id) const {
  return check(id) ? nullptr : slots_[id.index].mesh;
}

bool MeshTable::owned_by(protocol::MeshId id, ClientId client) const {
  return !check(id) && slots_[id.index].owner == client;
}

void MeshTable::free_slot(Slot& s) {
  s.live = false;
  s.persistent = false;
  s.mesh.reset();  // the memory goes now, unless a job in flight still holds it
  s.memory.release();
  s.bytes = 0;
}

bool MeshTable::release(protocol::MeshId id) {
  if (check(id)) return false;
  free_slot(slots_[id.index]);
  return true;
}

bool MeshTable::make_persistent(protocol::MeshId id) {
  if (check(id)) return false;
  slots_[id.index].persistent = true;
  return true;
}

bool MeshTable::is_persistent(protocol::MeshId id) const { return !check(id) && slots_[id.index].persistent; }

bool MeshTable::restore(protocol::MeshId id, std::shared_ptr<const Mesh> mesh, PeerKey peer, Reservation memory) {
  const uint64_t bytes = mesh_bytes(*mesh);
  if (id.is_null() || id.index >= limits_.max_meshes || admits(peer, bytes) != Refusal::None) return false;
  if (id.index < slots_.size() && slots_[id.index].live) return false;
  if (id.index >= slots_.size()) slots_.resize(id.index + 1);
  Slot& s = slots_[id.index];
  s.mesh = std::move(mesh);
  s.live = true;
  s.persistent = true;
  s.owner = 0;  // no connection: client ids start at 1
  s.peer = peer;
  s.bytes = bytes;
  s.memory = std::move(memory);
  s.generation = id.generation;
  return true;
}

size_t MeshTable::release_owned_by(ClientId client) {
  size_t n = 0;
  for (Slot& s : slots_)
    if (s.live && s.owner == client && !s.persistent) {
      free_slot(s);
      ++n;
    }
  return n;
}

size_t MeshTable::live() const {
  return static_cast<size_t>(std::count_if(slots_.begin(), slots_.end(), [](const Slot& s) { return s.live; }));
}

size_t MeshTable::owned_by(ClientId client) const {
  return static_cast<size_t>(
      std::count_if(slots_.begin(), slots_.end(), [&](const Slot& s) { return s.live && s.owner == client; }));
}

size_t MeshTable::live_of(PeerKey peer) const {
  return static_cast<size_t>(
      std::count_if(slots_.begin(), slots_.end(), [&](const Slot& s) { return s.live && s.peer == peer; }));
}

uint64_t MeshTable::bytes_of(PeerKey peer) const {
  uint64_t n = 0;
  for (const Slot& s : slots_)
    if (s.live && s.peer == peer) n += s.bytes;
  return n;
}

}  // namespace envmap::server
