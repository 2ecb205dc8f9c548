// The recorders and the saved requests' decoding (state_recording.h).
#include "server/state_recording.h"

#include <algorithm>

#include "protocol/codec.h"

namespace envmap::server {

namespace {

template <class T>
Result<T> saved_request(const WireRequest& saved, protocol::MessageType type, const protocol::Limits& limits) {
  if (!saved.body) return Error{"an empty record"};
  if (saved.version < protocol::kMinProtocolVersion || saved.version > protocol::kMaxProtocolVersion)
    return Error{"saved in protocol version " + std::to_string(saved.version) + ", which this daemon does not speak"};
  protocol::Frame frame;
  frame.header.type = static_cast<uint16_t>(type);
  frame.header.body_length = static_cast<uint32_t>(saved.body->size());
  frame.header.request_id = 1;  // any id but 0, which the protocol reserves for the daemon
  frame.body = *saved.body;
  protocol::DecodeResult<protocol::Request> request = protocol::decode_request(frame, limits, saved.version);
  if (!request) return Error{request.error().detail};
  if (T* m = std::get_if<T>(&request.value())) return std::move(*m);
  return Error{"the record holds another request"};
}

}  // namespace

WireRequest wire_request_of(const protocol::SelectScene& request) {
  std::vector<uint8_t> frame = protocol::encode(request, 0);
  frame.erase(frame.begin(), frame.begin() + protocol::kHeaderSize);
  return WireRequest{protocol::kMaxProtocolVersion, std::make_shared<const std::vector<uint8_t>>(std::move(frame))};
}

WireRequest kept_upload(std::vector<uint8_t> body, uint32_t version, MemoryBudget& budget) {
  struct Held {
    std::vector<uint8_t> bytes;
    Reservation memory;
  };
  auto held = std::make_shared<Held>();
  held->memory = budget.reserve_anyway(MemoryUse::Scene, body.size());
  held->bytes = std::move(body);
  return WireRequest{version, std::shared_ptr<const std::vector<uint8_t>>(held, &held->bytes)};
}

void record_scene(StateStore* store, const protocol::SelectScene& request, std::shared_ptr<const Mesh> mirror) {
  if (!store) return;
  WireRequest wire = wire_request_of(request);
  const bool room = request.room == protocol::RoomKind::BuiltinRoom;
  store->update([&](StateRecord& r) {
    r.scene = std::move(wire);
    r.scene_mesh = std::holds_alternative<protocol::MeshId>(request.object) ? std::move(mirror) : nullptr;
    if (room) r.environment.reset();  // the room's faces were captured again
  });
}

void record_environment(StateStore* store, WireRequest upload) {
  if (!store) return;
  store->update([&](StateRecord& r) { r.environment = std::move(upload); });
}

void record_configured_scene(StateStore* store) {
  if (!store) return;
  store->update([](StateRecord& r) {
    r.scene.reset();
    r.scene_mesh.reset();
    r.environment.reset();
    r.pose_index = 0;
    r.scene_index = 0;
  });
}

void record_pose(StateStore* store, uint32_t pose_index) {
  if (store) store->update([&](StateRecord& r) { r.pose_index = pose_index; });
}

void record_scene_index(StateStore* store, uint32_t scene_index) {
  if (store) store->update([&](StateRecord& r) { r.scene_index = scene_index; });
}

void record_kept_mesh(StateStore* store, KeptMeshRecord mesh) {
  if (!store) return;
  store->update([&](StateRecord& r) {
    std::erase_if(r.kept_meshes, [&](const KeptMeshRecord& k) { return k.id == mesh.id; });
    r.kept_meshes.push_back(std::move(mesh));
  });
}

void record_released_mesh(StateStore* store, protocol::MeshId id) {
  if (!store) return;
  store->update(
      [&](StateRecord& r) { std::erase_if(r.kept_meshes, [&](const KeptMeshRecord& k) { return k.id == id; }); });
}

Result<protocol::SelectScene> saved_scene(const WireRequest& saved, const protocol::Limits& limits) {
  return saved_request<protocol::SelectScene>(saved, protocol::MessageType::SelectScene, limits);
}

Result<protocol::UploadEnvironment> saved_environment(const WireRequest& saved, const protocol::Limits& limits) {
  return saved_request<protocol::UploadEnvironment>(saved, protocol::MessageType::UploadEnvironment, limits);
}

}  // namespace envmap::server
