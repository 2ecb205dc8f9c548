// The state file's format: what clients set that defines the picture, as bytes that can be checked
// before anything in them is trusted. The daemon writes it (state_store.h) so that a restart shows
// the scene it showed before; this file knows only the bytes.
//
//   offset  size  field
//        0     8  magic           "EMSTATE\0"
//        8     4  format version  u32, kStateFormatVersion
//       12     4  reserved        0
//       16     8  payload bytes   u64
//       24     4  payload CRC-32  u32 (IEEE 802.3, as zlib's crc32)
//       28     4  header CRC-32   u32 of bytes 0..27
//       32        payload: records, each u32 tag, u32 0, u64 length, then `length` bytes
//
// Every integer is little-endian, floats are IEEE 754 binary32 bit patterns. The records:
//   1 scene        u32 protocol version, then select_scene's body as the wire carries it (SPEC.md)
//   2 scene mesh   the selected mirror when the scene names an uploaded mesh (mesh layout below)
//   3 environment  u32 protocol version, then upload_environment's body exactly as it was uploaded
//   4 kiosk        u32 pose index (0: [scene.pose], i: the i-th preset), u32 scene-cycle index
//   5 kept mesh    u32 slot, u32 generation (its MeshId), u32 uid, u32 1 for a TCP peer, the mesh
// A mesh: u64 positions, u64 normals, u64 indices (counts), then 3 floats per position, 3 per
// normal, a u32 per index. The requests are kept in their wire form so that restoring one goes
// through the protocol's own decoder and the daemon's own checks, like a client's request: a state
// file can never make the daemon accept what a client could not send.
//
// decode_state refuses, with a reason for the log, a file that is short, has another magic, a format
// version it does not know (a newer daemon's file: never guessed at), a checksum that does not match,
// or a record that overruns the payload or repeats. A version bump is the only way to change the
// layout; unknown tags are refused rather than skipped, so that a file is restored whole or not at all.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "geometry/mesh.h"
#include "protocol/types.h"

namespace envmap::server {

inline constexpr uint32_t kStateFormatVersion = 1;
inline constexpr size_t kStateHeaderBytes = 32;

// CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF): crc32("123456789") = 0xCBF43926.
// `crc` continues an earlier value (0 to start).
uint32_t crc32(std::span<const uint8_t> bytes, uint32_t crc = 0);

// A request in its wire form: the protocol version it was sent in and its body.
struct WireRequest {
  uint32_t version = 0;
  std::shared_ptr<const std::vector<uint8_t>> body;  // shared: the daemon's record and a write in flight
};

struct KeptMeshRecord {
  protocol::MeshId id;
  uint32_t uid = 0;
  bool tcp = false;
  std::shared_ptr<const Mesh> mesh;
};

// What the state file holds. Empty parts are what the configuration gives at start.
struct StateRecord {
  std::optional<WireRequest> scene;        // the last select_scene (a client's or a button's)
  std::shared_ptr<const Mesh> scene_mesh;  // its mirror, when it names an uploaded mesh
  std::optional<WireRequest> environment;  // the last upload_environment since the room was chosen
  uint32_t pose_index = 0;
  uint32_t scene_index = 0;
  std::vector<KeptMeshRecord> kept_meshes;  // meshes kept with keep_mesh

  bool empty() const { return !scene && !environment && pose_index == 0 && scene_index == 0 && kept_meshes.empty(); }
};

// The bytes encode_state will write, without writing them (what the writer reserves first).
uint64_t encoded_state_bytes(const StateRecord& record);
std::vector<uint8_t> encode_state(const StateRecord& record);
// The record, or why the bytes are not a state file this daemon can read.
Result<StateRecord> decode_state(std::span<const uint8_t> bytes);

}  // namespace envmap::server
