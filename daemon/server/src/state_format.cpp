// The state file's bytes (state_format.h): a header with a version and two checksums, then records.
#include "server/state_format.h"

#include <array>
#include <bit>
#include <cstring>

namespace envmap::server {

namespace {

constexpr std::array<uint8_t, 8> kStateMagic = {'E', 'M', 'S', 'T', 'A', 'T', 'E', 0};

enum Tag : uint32_t { kScene = 1, kSceneMesh = 2, kEnvironment = 3, kKiosk = 4, kKeptMesh = 5 };
constexpr uint64_t kRecordHeaderBytes = 16;

constexpr std::array<uint32_t, 256> make_crc_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr std::array<uint32_t, 256> kCrcTable = make_crc_table();

// Little-endian appends, byte by byte: the file reads the same on every machine.
void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<uint8_t>& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_f32(std::vector<uint8_t>& out, float v) { put_u32(out, std::bit_cast<uint32_t>(v)); }
void put_bytes(std::vector<uint8_t>& out, const std::vector<uint8_t>& b) { out.insert(out.end(), b.begin(), b.end()); }

uint64_t mesh_record_bytes(const Mesh& m) {
  return 24 + 12 * uint64_t{m.positions.size()} + 12 * uint64_t{m.normals.size()} + 4 * uint64_t{m.indices.size()};
}

void put_mesh(std::vector<uint8_t>& out, const Mesh& m) {
  put_u64(out, m.positions.size());
  put_u64(out, m.normals.size());
  put_u64(out, m.indices.size());
  for (const glm::vec3& p : m.positions)
    for (int i = 0; i < 3; ++i) put_f32(out, p[i]);
  for (const glm::vec3& n : m.normals)
    for (int i = 0; i < 3; ++i) put_f32(out, n[i]);
  for (uint32_t i : m.indices) put_u32(out, i);
}

void begin_record(std::vector<uint8_t>& out, uint32_t tag, uint64_t length) {
  put_u32(out, tag);
  put_u32(out, 0);
  put_u64(out, length);
}

uint64_t wire_request_bytes(const WireRequest& r) { return 4 + (r.body ? r.body->size() : 0); }

void put_wire_request(std::vector<uint8_t>& out, uint32_t tag, const WireRequest& r) {
  begin_record(out, tag, wire_request_bytes(r));
  put_u32(out, r.version);
  if (r.body) put_bytes(out, *r.body);
}

uint64_t payload_bytes(const StateRecord& r) {
  uint64_t n = 0;
  if (r.scene) n += kRecordHeaderBytes + wire_request_bytes(*r.scene);
  if (r.scene_mesh) n += kRecordHeaderBytes + mesh_record_bytes(*r.scene_mesh);
  if (r.environment) n += kRecordHeaderBytes + wire_request_bytes(*r.environment);
  n += kRecordHeaderBytes + 8;
  for (const KeptMeshRecord& k : r.kept_meshes) n += kRecordHeaderBytes + 16 + mesh_record_bytes(*k.mesh);
  return n;
}

// Reads what the writer wrote, refusing to read past the end.
class Reader {
 public:
  explicit Reader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  size_t left() const { return bytes_.size() - at_; }
  bool u32(uint32_t& v) {
    if (left() < 4) return false;
    v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t{bytes_[at_ + static_cast<size_t>(i)]} << (8 * i);
    at_ += 4;
    return true;
  }
  bool u64(uint64_t& v) {
    if (left() < 8) return false;
    v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t{bytes_[at_ + static_cast<size_t>(i)]} << (8 * i);
    at_ += 8;
    return true;
  }
  bool f32(float& v) {
    uint32_t bits = 0;
    if (!u32(bits)) return false;
    v = std::bit_cast<float>(bits);
    return true;
  }
  std::span<const uint8_t> take(size_t n) {
    std::span<const uint8_t> s = bytes_.subspan(at_, n);
    at_ += n;
    return s;
  }

 private:
  std::span<const uint8_t> bytes_;
  size_t at_ = 0;
};

Result<std::shared_ptr<const Mesh>> read_mesh(Reader& in) {
  uint64_t np = 0, nn = 0, ni = 0;
  if (!in.u64(np) || !in.u64(nn) || !in.u64(ni)) return Error{"a mesh record is shorter than its counts"};
  // The counts are checked against the bytes there before anything is allocated for them.
  const uint64_t left = in.left();
  if (np > left / 12 || nn > left / 12 || ni > left / 4 || 12 * np + 12 * nn + 4 * ni != left)
    return Error{"a mesh record's counts do not match its length"};
  auto mesh = std::make_shared<Mesh>();
  mesh->positions.resize(np);
  mesh->normals.resize(nn);
  mesh->indices.resize(ni);
  for (glm::vec3& p : mesh->positions)
    for (int i = 0; i < 3; ++i) in.f32(p[i]);
  for (glm::vec3& n : mesh->normals)
    for (int i = 0; i < 3; ++i) in.f32(n[i]);
  for (uint32_t& i : mesh->indices) in.u32(i);
  return std::shared_ptr<const Mesh>(std::move(mesh));
}

Result<WireRequest> read_wire_request(Reader& in) {
  WireRequest r;
  if (!in.u32(r.version)) return Error{"a request record is shorter than its version"};
  std::span<const uint8_t> body = in.take(in.left());
  r.body = std::make_shared<const std::vector<uint8_t>>(body.begin(), body.end());
  return r;
}

std::string tag_name(uint32_t tag) {
  switch (tag) {
    case kScene: return "scene";
    case kSceneMesh: return "scene mesh";
    case kEnvironment: return "environment";
    case kKiosk: return "kiosk";
    case kKeptMesh: return "kept mesh";
    default: return "unknown (" + std::to_string(tag) + ")";
  }
}

}  // namespace

uint32_t crc32(std::span<const uint8_t> bytes, uint32_t crc) {
  crc = ~crc;
  for (uint8_t b : bytes) crc = kCrcTable[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

uint64_t encoded_state_bytes(const StateRecord& record) { return kStateHeaderBytes + payload_bytes(record); }

std::vector<uint8_t> encode_state(const StateRecord& r) {
  std::vector<uint8_t> out;
  out.reserve(encoded_state_bytes(r));
  out.insert(out.end(), kStateMagic.begin(), kStateMagic.end());
  put_u32(out, kStateFormatVersion);
  put_u32(out, 0);
  put_u64(out, payload_bytes(r));
  put_u32(out, 0);  // the payload's CRC, filled in below
  put_u32(out, 0);  // the header's
  if (r.scene) put_wire_request(out, kScene, *r.scene);
  if (r.scene_mesh) {
    begin_record(out, kSceneMesh, mesh_record_bytes(*r.scene_mesh));
    put_mesh(out, *r.scene_mesh);
  }
  if (r.environment) put_wire_request(out, kEnvironment, *r.environment);
  begin_record(out, kKiosk, 8);
  put_u32(out, r.pose_index);
  put_u32(out, r.scene_index);
  for (const KeptMeshRecord& k : r.kept_meshes) {
    begin_record(out, kKeptMesh, 16 + mesh_record_bytes(*k.mesh));
    put_u32(out, k.id.index);
    put_u32(out, k.id.generation);
    put_u32(out, k.uid);
    put_u32(out, k.tcp ? 1 : 0);
    put_mesh(out, *k.mesh);
  }
  const uint32_t payload_crc = crc32(std::span<const uint8_t>(out).subspan(kStateHeaderBytes));
  for (int i = 0; i < 4; ++i) out[24 + static_cast<size_t>(i)] = static_cast<uint8_t>(payload_crc >> (8 * i));
  const uint32_t header_crc = crc32(std::span<const uint8_t>(out).first(28));
  for (int i = 0; i < 4; ++i) out[28 + static_cast<size_t>(i)] = static_cast<uint8_t>(header_crc >> (8 * i));
  return out;
}

Result<StateRecord> decode_state(std::span<const uint8_t> bytes) {
  if (bytes.size() < kStateHeaderBytes)
    return Error{"truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                 std::to_string(kStateHeaderBytes) + "-byte header"};
  if (std::memcmp(bytes.data(), kStateMagic.data(), kStateMagic.size()) != 0) return Error{"not a state file (magic)"};
  Reader header(bytes.first(kStateHeaderBytes));
  header.take(8);
  uint32_t version = 0, reserved = 0, payload_crc = 0, header_crc = 0;
  uint64_t payload = 0;
  header.u32(version);
  header.u32(reserved);
  header.u64(payload);
  header.u32(payload_crc);
  header.u32(header_crc);
  if (crc32(bytes.first(28)) != header_crc) return Error{"the header's checksum does not match"};
  if (version != kStateFormatVersion)
    return Error{"format version " + std::to_string(version) + ", this daemon reads version " +
                 std::to_string(kStateFormatVersion) +
                 (version > kStateFormatVersion ? " (written by a newer one)" : "")};
  if (bytes.size() - kStateHeaderBytes != payload)
    return Error{(bytes.size() - kStateHeaderBytes < payload ? "truncated: " : "trailing bytes: ") +
                 std::to_string(bytes.size()) + " bytes, the header says " +
                 std::to_string(payload + kStateHeaderBytes)};
  const std::span<const uint8_t> body = bytes.subspan(kStateHeaderBytes);
  if (crc32(body) != payload_crc) return Error{"the payload's checksum does not match"};

  StateRecord r;
  Reader in(body);
  uint32_t seen = 0;  // a bit per tag that may occur once
  bool kiosk = false;
  while (in.left() > 0) {
    uint32_t tag = 0, zero = 0;
    uint64_t length = 0;
    if (!in.u32(tag) || !in.u32(zero) || !in.u64(length)) return Error{"a record header is cut off"};
    if (length > in.left()) return Error{"the " + tag_name(tag) + " record overruns the file"};
    Reader rec(in.take(length));
    if (tag != kKeptMesh) {
      if (tag == 0 || tag > kKeptMesh) return Error{"a record of " + tag_name(tag) + " tag"};
      if (seen & (1u << tag)) return Error{"the " + tag_name(tag) + " record repeats"};
      seen |= 1u << tag;
    }
    switch (tag) {
      case kScene:
      case kEnvironment: {
        Result<WireRequest> w = read_wire_request(rec);
        if (!w) return w.error();
        (tag == kScene ? r.scene : r.environment) = std::move(w.value());
        break;
      }
      case kSceneMesh: {
        Result<std::shared_ptr<const Mesh>> m = read_mesh(rec);
        if (!m) return m.error();
        r.scene_mesh = std::move(m.value());
        break;
      }
      case kKiosk:
        if (length != 8 || !rec.u32(r.pose_index) || !rec.u32(r.scene_index))
          return Error{"the kiosk record is not 8 bytes"};
        kiosk = true;
        break;
      case kKeptMesh: {
        KeptMeshRecord k;
        uint32_t tcp = 0;
        if (!rec.u32(k.id.index) || !rec.u32(k.id.generation) || !rec.u32(k.uid) || !rec.u32(tcp))
          return Error{"a kept mesh record is cut off"};
        k.tcp = tcp != 0;
        Result<std::shared_ptr<const Mesh>> m = read_mesh(rec);
        if (!m) return m.error();
        k.mesh = std::move(m.value());
        r.kept_meshes.push_back(std::move(k));
        break;
      }
      default: break;
    }
  }
  if (!kiosk) return Error{"the kiosk record is missing"};
  if (r.scene_mesh && !r.scene) return Error{"a scene mesh without a scene"};
  return r;
}

}  // namespace envmap::server
