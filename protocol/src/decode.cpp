// The decoder: one body parser per message, in the field order of SPEC.md §5, then the field rules
// of validate(). A parser checks each count against its limit and against the bytes left, in 64-bit
// arithmetic, before it allocates for the count.
#include <string>

#include "protocol/codec.h"
#include "wire_reader.h"

namespace envmap::protocol {

namespace {

using detail::align8;
using detail::checked_mul;
using detail::WireReader;

// Checks `count` against `limit`; the error names the field and the limit.
bool check_count(WireReader& r, uint64_t count, uint64_t limit, std::string_view field, std::string_view limit_name) {
  if (r.ok() && count > limit)
    r.fail(ErrorCode::LimitExceeded, std::string(field) + " " + std::to_string(count) + " exceeds " +
                                         std::string(limit_name) + " " + std::to_string(limit));
  return r.ok();
}

// True when count elements of elem_size bytes are present; the product cannot wrap in 64 bits for a
// u32 count, but checked_mul keeps that true for any caller.
bool has_array(WireReader& r, uint64_t count, uint64_t elem_size, std::string_view what) {
  const std::optional<uint64_t> size = checked_mul(count, elem_size);
  if (!size) {
    r.fail(ErrorCode::LimitExceeded, std::string(what) + " size overflows 64 bits");
    return false;
  }
  return r.has(*size, what);
}

std::string read_string(WireReader& r, uint32_t length, const Limits& limits, std::string_view field) {
  if (!check_count(r, length, limits.max_string_bytes, field, "max_string_bytes")) return {};
  const std::span<const uint8_t> bytes = r.bytes(length, field);
  r.pad8(field);
  return std::string(bytes.begin(), bytes.end());
}

std::vector<Vec3f> read_vec3_array(WireReader& r, uint32_t count, std::string_view field) {
  std::vector<Vec3f> out;
  if (!has_array(r, count, 12, field)) return out;
  out.resize(count);
  for (Vec3f& v : out) v = r.vec3();
  r.pad8(field);
  return out;
}

std::vector<uint32_t> read_u32_array(WireReader& r, uint32_t count, std::string_view field) {
  std::vector<uint32_t> out;
  if (!has_array(r, count, 4, field)) return out;
  out.resize(count);
  for (uint32_t& v : out) v = r.u32();
  r.pad8(field);
  return out;
}

// A list of enum values of a capability (hello_reply): at most one of each value.
template <class E>
std::vector<E> read_enum_list(WireReader& r, uint32_t count, uint32_t value_count, std::string_view field) {
  std::vector<E> out;
  if (!check_count(r, count, value_count, field, "the number of known values")) return out;
  if (!has_array(r, count, 4, field)) return out;
  out.reserve(count);
  for (uint32_t i = 0; i < count && r.ok(); ++i) out.push_back(r.enumeration<E>(field, value_count));
  r.pad8(field);
  return out;
}

Hello parse_hello(WireReader& r, const Limits& limits) {
  Hello m;
  m.min_version = r.u32();
  m.max_version = r.u32();
  const uint32_t name_length = r.u32();
  r.reserved_u32("reserved");
  m.client_name = read_string(r, name_length, limits, "client_name");
  return m;
}

SelectScene parse_select_scene(WireReader& r, const Limits&) {
  SelectScene m;
  const auto kind = r.enumeration<ObjectKind>("object_kind", kObjectKindCount);
  r.reserved_u32("reserved");
  // The four parameter words; each kind leaves its unused words reserved.
  switch (kind) {
    case ObjectKind::UvSphere: {
      UvSphereParams p;
      p.rings = r.u32();
      p.segments = r.u32();
      p.radius = r.f32();
      r.reserved_u32("params[3]");
      m.object = p;
      break;
    }
    case ObjectKind::Icosphere: {
      IcosphereParams p;
      p.level = r.u32();
      p.radius = r.f32();
      r.reserved_u32("params[2]");
      r.reserved_u32("params[3]");
      m.object = p;
      break;
    }
    case ObjectKind::Torus: {
      TorusParams p;
      p.major_radius = r.f32();
      p.minor_radius = r.f32();
      p.major_segments = r.u32();
      p.minor_segments = r.u32();
      m.object = p;
      break;
    }
    case ObjectKind::SmoothCube: {
      SmoothCubeParams p;
      p.subdivisions = r.u32();
      p.half_size = r.f32();
      r.reserved_u32("params[2]");
      r.reserved_u32("params[3]");
      m.object = p;
      break;
    }
    case ObjectKind::UploadedMesh: {
      MeshId id;
      id.index = r.u32();
      id.generation = r.u32();
      r.reserved_u32("params[2]");
      r.reserved_u32("params[3]");
      m.object = id;
      break;
    }
  }
  m.room = r.enumeration<RoomKind>("room", kRoomKindCount);
  m.room_half_size = r.f32();
  m.object_transform = r.mat4();
  return m;
}

UploadMesh parse_upload_mesh(WireReader& r, const Limits& limits) {
  UploadMesh m;
  const uint32_t vertex_count = r.u32();
  const uint32_t index_count = r.u32();
  if (!check_count(r, vertex_count, limits.max_mesh_vertices, "vertex_count", "max_mesh_vertices")) return m;
  if (!check_count(r, index_count, limits.max_mesh_indices, "index_count", "max_mesh_indices")) return m;
  // All three arrays must be there before any is allocated.
  const uint64_t needed = 2 * align8(uint64_t{vertex_count} * 12) + align8(uint64_t{index_count} * 4);
  if (!r.has(needed, "positions, normals and indices")) return m;
  m.positions = read_vec3_array(r, vertex_count, "positions");
  m.normals = read_vec3_array(r, vertex_count, "normals");
  m.indices = read_u32_array(r, index_count, "indices");
  return m;
}

ReleaseMesh parse_release_mesh(WireReader& r, const Limits&) {
  ReleaseMesh m;
  m.mesh.index = r.u32();
  m.mesh.generation = r.u32();
  return m;
}

// Image sizes are checked by validate(), against the data then in hand. Version 2 adds the exposure
// (and a reserved word) after image_count, and the HDR formats.
UploadEnvironment parse_upload_environment(WireReader& r, const Limits&, uint32_t version) {
  UploadEnvironment m;
  m.layout = r.enumeration<EnvironmentLayout>("layout", kEnvironmentLayoutCount);
  const uint32_t image_count = r.u32();
  if (version >= 2) {
    m.exposure_stops = r.f32();
    r.reserved_u32("reserved");
  }
  const uint32_t format_count = version >= 2 ? kEnvironmentImageFormatCount : kImageFormatCount;
  const uint32_t expected = m.layout == EnvironmentLayout::SixFaces ? 6 : 1;
  if (r.ok() && image_count != expected) {
    r.fail(ErrorCode::InvalidField,
           "image_count " + std::to_string(image_count) + " is not " + std::to_string(expected) + " for this layout");
    return m;
  }
  std::vector<uint32_t> byte_lengths;
  for (uint32_t i = 0; i < image_count && r.ok(); ++i) {
    const std::string field = "images[" + std::to_string(i) + "]";
    EnvironmentImage image;
    image.format = r.enumeration<ImageFormat>(field + ".format", format_count);
    image.width = r.u32();
    image.height = r.u32();
    byte_lengths.push_back(r.u32());
    m.images.push_back(std::move(image));
  }
  if (!r.ok()) return m;
  // Every image must be present before the first is copied (a short body costs no allocation).
  uint64_t needed = 0;
  for (uint32_t length : byte_lengths) needed += align8(length);
  if (!r.has(needed, "image data")) return m;
  for (size_t i = 0; i < m.images.size(); ++i) {
    const std::span<const uint8_t> data = r.bytes(byte_lengths[i], "image data");
    m.images[i].data.assign(data.begin(), data.end());
    r.pad8("image data");
  }
  return m;
}

// Version 3 adds the request's quality after delivery (SPEC.md §5.6).
Render parse_render(WireReader& r, const Limits&, uint32_t version) {
  Render m;
  m.eye = r.vec3();
  m.target = r.vec3();
  m.up = r.vec3();
  m.vertical_fov_deg = r.f32();
  m.width = r.u32();
  m.height = r.u32();
  m.mode = r.enumeration<RenderMode>("mode", kRenderModeCount);
  m.box_projection = r.boolean("box_projection");
  m.format = r.enumeration<ImageFormat>("format", kImageFormatCount);
  m.delivery = r.enumeration<Delivery>("delivery", kDeliveryCount);
  if (version >= 3) {
    RenderQuality& q = m.quality.emplace();
    q.flags = r.u32();
    q.max_direction_error = r.f32();
    q.texture_filter = r.enumeration<TextureFilter>("texture_filter", kTextureFilterCount);
    q.reference_samples = r.u32();
  }
  return m;
}

// Version 3 adds the request's refinement after gutter (SPEC.md §5.8).
GetUvs parse_get_uvs(WireReader& r, const Limits&, uint32_t version) {
  GetUvs m;
  m.eye = r.vec3();
  m.cull_backfaces = r.boolean("cull_backfaces");
  m.object_transform = r.mat4();
  m.uv_kind = r.enumeration<UvKind>("uv_kind", kUvKindCount);
  m.atlas_layout = r.enumeration<AtlasLayout>("atlas_layout", kAtlasLayoutCount);
  m.face_size = r.u32();
  m.gutter = r.u32();
  if (version >= 3) {
    UvQuality& q = m.quality.emplace();
    q.flags = r.u32();
    q.max_direction_error = r.f32();
  }
  return m;
}

GetStats parse_get_stats(WireReader&, const Limits&) { return {}; }

Ping parse_ping(WireReader& r, const Limits&) { return Ping{r.u64()}; }

ReleaseFrame parse_release_frame(WireReader& r, const Limits&) { return ReleaseFrame{r.u64()}; }

GetResources parse_get_resources(WireReader&, const Limits&) { return {}; }

KeepMesh parse_keep_mesh(WireReader& r, const Limits&) {
  KeepMesh m;
  m.mesh.index = r.u32();
  m.mesh.generation = r.u32();
  return m;
}

GetAtlas parse_get_atlas(WireReader& r, const Limits&) {
  GetAtlas m;
  m.format = r.enumeration<ImageFormat>("format", kImageFormatCount);
  m.delivery = r.enumeration<Delivery>("delivery", kDeliveryCount);
  m.level = r.u32();
  r.reserved_u32("reserved");
  return m;
}

Subscribe parse_subscribe(WireReader& r, const Limits&) {
  Subscribe m;
  m.events = r.u32();
  r.reserved_u32("reserved");
  return m;
}

Ack parse_ack(WireReader&, const Limits&) { return {}; }

Limits read_limits(WireReader& r) {
  Limits l;
  l.max_frame_bytes = r.u32();
  l.max_string_bytes = r.u32();
  l.max_image_dimension = r.u32();
  l.max_mesh_vertices = r.u32();
  l.max_mesh_indices = r.u32();
  l.max_scene_triangles = r.u32();
  l.max_uv_vertices = r.u32();
  l.max_uv_indices = r.u32();
  return l;
}

HelloReply parse_hello_reply(WireReader& r, const Limits& limits) {
  HelloReply m;
  m.version = r.u32();
  m.capabilities.active_backend = r.enumeration<Backend>("active_backend", kBackendCount);
  const uint32_t mode_count = r.u32();
  const uint32_t format_count = r.u32();
  const uint32_t delivery_count = r.u32();
  const uint32_t backend_count = r.u32();
  const uint32_t description_length = r.u32();
  r.reserved_u32("reserved");
  m.limits = read_limits(r);
  Capabilities& c = m.capabilities;
  // The layout follows the message's own version (offset 0, frozen): the decoder does not know the
  // connection's version yet.
  uint32_t reason_length = 0;
  if (m.version >= 2) {
    c.requested_backend = r.enumeration<BackendRequest>("requested_backend", kBackendRequestCount);
    reason_length = r.u32();
  }
  c.modes = read_enum_list<RenderMode>(r, mode_count, kRenderModeCount, "modes");
  c.formats = read_enum_list<ImageFormat>(r, format_count, kImageFormatCount, "formats");
  c.deliveries = read_enum_list<Delivery>(r, delivery_count, kDeliveryCount, "deliveries");
  c.backends = read_enum_list<Backend>(r, backend_count, kBackendCount, "backends");
  m.server_description = read_string(r, description_length, limits, "server_description");
  if (m.version >= 2) c.backend_fallback_reason = read_string(r, reason_length, limits, "backend_fallback_reason");
  return m;
}

MeshUploaded parse_mesh_uploaded(WireReader& r, const Limits&) {
  MeshUploaded m;
  m.mesh.index = r.u32();
  m.mesh.generation = r.u32();
  return m;
}

RenderedFrame parse_frame(WireReader& r, const Limits& limits, uint32_t version) {
  RenderedFrame m;
  m.width = r.u32();
  m.height = r.u32();
  m.mode = r.enumeration<RenderMode>("mode", kRenderModeCount);
  m.format = r.enumeration<ImageFormat>("format", kImageFormatCount);
  m.delivery = r.enumeration<Delivery>("delivery", kDeliveryCount);
  r.reserved_u32("reserved");
  const uint64_t byte_length = r.u64();
  m.sequence = r.u64();
  m.timing.queue_ns = r.u64();
  m.timing.uv_ns = r.u64();
  m.timing.render_ns = r.u64();
  m.timing.readback_ns = r.u64();
  m.timing.encode_ns = r.u64();
  if (version >= 2) m.environment_generation = r.u64();
  if (!check_count(r, byte_length, limits.max_frame_bytes, "byte_length", "max_frame_bytes")) return m;
  if (m.delivery == Delivery::Memfd) {
    m.memfd_size = byte_length;  // the image is in the fd; nothing follows in the body
    return m;
  }
  const std::span<const uint8_t> data = r.bytes(byte_length, "inline image");
  m.inline_data.assign(data.begin(), data.end());
  r.pad8("inline image");
  return m;
}

UvBufferReply parse_uv_buffer(WireReader& r, const Limits& limits, uint32_t version) {
  UvBufferReply m;
  const uint32_t vertex_count = r.u32();
  const uint32_t index_count = r.u32();
  m.uv_kind = r.enumeration<UvKind>("uv_kind", kUvKindCount);
  m.atlas_layout = r.enumeration<AtlasLayout>("atlas_layout", kAtlasLayoutCount);
  m.face_size = r.u32();
  m.gutter = r.u32();
  const uint32_t atlas_width = r.u32();
  const uint32_t atlas_height = r.u32();
  for (FaceRange& f : m.faces) {
    f.first_index = r.u32();
    f.index_count = r.u32();
  }
  UvCounters& c = m.counters;
  for (uint64_t* v : {&c.triangles_in, &c.culled, &c.clipped, &c.subdivided, &c.triangles_out, &c.generate_ns})
    *v = r.u64();
  if (version >= 2) m.environment_generation = r.u64();
  if (!r.ok()) return m;
  // The atlas size is redundant on the wire (a client need not know the layout rules); it must agree.
  const AtlasExtent extent = atlas_extent(m.atlas_layout, m.face_size, m.gutter);
  if (extent.width != atlas_width || extent.height != atlas_height) {
    r.fail(ErrorCode::InvalidField, "atlas size " + std::to_string(atlas_width) + "x" + std::to_string(atlas_height) +
                                        " disagrees with its layout (" + std::to_string(extent.width) + "x" +
                                        std::to_string(extent.height) + ")");
    return m;
  }
  if (!check_count(r, vertex_count, limits.max_uv_vertices, "vertex_count", "max_uv_vertices")) return m;
  if (!check_count(r, index_count, limits.max_uv_indices, "index_count", "max_uv_indices")) return m;
  if (!r.has(uint64_t{vertex_count} * 48 + align8(uint64_t{index_count} * 4), "vertices and indices")) return m;
  m.vertices.resize(vertex_count);
  for (UvVertex& v : m.vertices) {
    v.position = r.vec3();
    v.normal = r.vec3();
    v.uv = r.vec2();
    v.uvq = r.vec3();
    v.face = r.u32();
  }
  m.indices = read_u32_array(r, index_count, "indices");
  return m;
}

// Version 3: a count, a reserved word, then the counters (a NUL-padded name, a u64): the thirteen
// named fields first, by their names and in their order (one encoding per reply: the encoder writes
// them so, and the decoder accepts nothing else), then the rest, whose names validate() checks.
StatsReply parse_stats(WireReader& r, const Limits&, uint32_t version) {
  StatsReply m;
  if (version < 3) {
    for (const StatsField& f : kStatsFields) m.*f.member = r.u64();
    return m;
  }
  const uint32_t count = r.u32();
  r.reserved_u32("reserved");
  if (r.ok() && (count > kMaxStatsCounters || count < kStatsFields.size())) {
    r.fail(ErrorCode::InvalidField, "count " + std::to_string(count) + " is not " +
                                        std::to_string(kStatsFields.size()) + " to " +
                                        std::to_string(kMaxStatsCounters) + " counters");
    return m;
  }
  if (!r.has(uint64_t{count} * (kStatsNameBytes + 8), "counters")) return m;
  m.counter_list = true;
  std::vector<StatsCounter>& more = m.more;
  for (uint32_t i = 0; i < count && r.ok(); ++i) {
    const std::span<const uint8_t> field = r.bytes(kStatsNameBytes, "counter name");
    std::string name(field.begin(), field.end());
    const size_t nul = name.find('\0');
    // Everything after the first NUL must be NUL too (one encoding per name).
    if (nul == std::string::npos || name.find_first_not_of('\0', nul) != std::string::npos) {
      r.fail(ErrorCode::InvalidField, "counters[" + std::to_string(i) + "].name is not NUL-padded");
      return m;
    }
    name.resize(nul);
    const uint64_t value = r.u64();
    if (i < kStatsFields.size()) {
      if (name != kStatsFields[i].name) {
        r.fail(ErrorCode::InvalidField,
               "counters[" + std::to_string(i) + "] is '" + name + "', not " + std::string(kStatsFields[i].name));
        return m;
      }
      m.*kStatsFields[i].member = value;
    } else {
      more.push_back({std::move(name), value});
    }
  }
  return m;
}

Pong parse_pong(WireReader& r, const Limits&) { return Pong{r.u64()}; }

ResourcesReply parse_resources(WireReader& r, const Limits&) {
  ResourcesReply m;
  for (uint64_t* v : {&m.memory_budget, &m.memory_used, &m.memory_peak, &m.meshes_bytes, &m.scene_bytes, &m.input_bytes,
                      &m.output_bytes, &m.memfd_bytes, &m.work_bytes, &m.over_budget_refusals, &m.jobs_cancelled})
    *v = r.u64();
  for (uint32_t* v : {&m.clients_connected, &m.max_clients, &m.peer_connections, &m.max_connections_per_peer,
                      &m.connection_meshes, &m.max_meshes_per_peer, &m.memfd_frames_in_flight, &m.max_memfd_frames,
                      &m.hello_timeout_ms, &m.idle_timeout_ms})
    *v = r.u32();
  return m;
}

AtlasReply parse_atlas(WireReader& r, const Limits& limits) {
  AtlasReply m;
  const uint32_t width = r.u32();
  const uint32_t height = r.u32();
  m.atlas_layout = r.enumeration<AtlasLayout>("atlas_layout", kAtlasLayoutCount);
  m.face_size = r.u32();
  m.gutter = r.u32();
  m.format = r.enumeration<ImageFormat>("format", kImageFormatCount);
  m.delivery = r.enumeration<Delivery>("delivery", kDeliveryCount);
  m.level = r.u32();
  const uint64_t byte_length = r.u64();
  m.environment_generation = r.u64();
  m.sequence = r.u64();
  m.encode_ns = r.u64();
  if (!r.ok()) return m;
  // No atlas has a level past 6 (gutters of at most 64 texels); which levels this one has, validate()
  // checks with the face size and gutter ranges.
  if (m.level > kMaxAtlasLevel) {
    r.fail(ErrorCode::InvalidField,
           "atlas level " + std::to_string(m.level) + " is outside [0, " + std::to_string(kMaxAtlasLevel) + "]");
    return m;
  }
  // As uv_buffer's: the size is redundant on the wire and must agree with the layout.
  const AtlasExtent extent = m.extent();
  if (extent.width != width || extent.height != height) {
    r.fail(ErrorCode::InvalidField, "atlas size " + std::to_string(width) + "x" + std::to_string(height) +
                                        " disagrees with its layout (" + std::to_string(extent.width) + "x" +
                                        std::to_string(extent.height) + ")");
    return m;
  }
  if (!check_count(r, byte_length, limits.max_frame_bytes, "byte_length", "max_frame_bytes")) return m;
  if (m.delivery == Delivery::Memfd) {
    m.memfd_size = byte_length;
    return m;
  }
  const std::span<const uint8_t> data = r.bytes(byte_length, "inline image");
  m.inline_data.assign(data.begin(), data.end());
  r.pad8("inline image");
  return m;
}

Event parse_event(WireReader& r, const Limits&) {
  Event m;
  m.kind = r.enumeration<EventKind>("kind", kEventKindCount);
  m.faces = r.u32();
  m.generation = r.u64();
  return m;
}

ErrorReply parse_error(WireReader& r, const Limits& limits) {
  ErrorReply m;
  const uint32_t code = r.u32();
  const uint32_t failed_type = r.u32();
  const uint32_t message_length = r.u32();
  r.reserved_u32("reserved");
  if (r.ok() && !is_known_error_code(code))
    r.fail(ErrorCode::InvalidField, "code " + std::to_string(code) + " is unknown");
  if (r.ok() && failed_type > 0xFFFF)
    r.fail(ErrorCode::InvalidField, "failed_type " + std::to_string(failed_type) + " is not a u16 value");
  m.code = static_cast<ErrorCode>(code);
  m.failed_type = static_cast<uint16_t>(failed_type);
  m.message = read_string(r, message_length, limits, "message");
  return m;
}

std::string hex16(uint16_t value) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s = "0x";
  for (int shift = 12; shift >= 0; shift -= 4) s += kHex[(value >> shift) & 0xF];
  return s;
}

// Parses the body of one message type, then applies validate(): the whole per-type pipeline.
// `parse` is the type's parse_<wire name>; those whose layout differs between versions take the
// connection's version too.
template <class T, class Parse>
DecodeResult<Message> decode_body(const FrameHeader& header, std::span<const uint8_t> body, const Limits& limits,
                                  uint32_t version, Parse parse) {
  WireReader reader(body, message_type_name(message_type_of<T>()));
  T message = [&] {
    if constexpr (std::is_invocable_v<Parse, WireReader&, const Limits&, uint32_t>)
      return parse(reader, limits, version);
    else
      return parse(reader, limits);
  }();
  reader.finish();
  if (!reader.ok()) return reader.error();
  if (std::optional<MessageError> invalid = validate(message, limits)) return *std::move(invalid);
  // Only a memfd frame carries an fd, and it always does: the flag tells the receiver's I/O layer to
  // take one from its queue, so flag and delivery must agree.
  bool wants_fd = false;
  if constexpr (std::is_same_v<T, RenderedFrame> || std::is_same_v<T, AtlasReply>)
    wants_fd = message.delivery == Delivery::Memfd;
  if (header.fd_attached() != wants_fd)
    return MessageError{ErrorCode::InvalidFlags, std::string(message_type_name(message_type_of<T>())) +
                                                     (wants_fd ? ": memfd delivery without the fd flag"
                                                               : ": fd flag on a message that carries no fd")};
  return Message(std::move(message));
}

}  // namespace

DecodeResult<Message> decode_message(const FrameHeader& header, std::span<const uint8_t> body, const Limits& limits,
                                     uint32_t version) {
  const std::string type_text = "type " + hex16(header.type);
  if (!is_known_message_type(header.type))
    return MessageError{ErrorCode::UnknownMessageType, "unknown message " + type_text};
  const std::string_view name = message_type_name(header.message_type());
  if ((header.flags & ~kKnownFlags) != 0)
    return MessageError{ErrorCode::InvalidFlags, std::string(name) + ": reserved flag bits set"};
  // Id 0 is reserved for what answers no request: an error not tied to one (a broken stream), and a
  // pushed event, which always carries it. A request must not use it.
  const bool pushed = header.message_type() == MessageType::Event;
  if (header.request_id == 0 && header.message_type() != MessageType::Error && !pushed)
    return MessageError{ErrorCode::InvalidRequestId, std::string(name) + ": request id 0 is reserved"};
  if (pushed && header.request_id != 0)
    return MessageError{ErrorCode::InvalidRequestId,
                        std::string(name) + ": an event answers no request; its id must be 0"};
  switch (header.message_type()) {
#define ENVMAP_DECODE_CASE(Enumerator, value, wire, Struct, since) \
  case MessageType::Enumerator: return decode_body<Struct>(header, body, limits, version, parse_##wire);
    ENVMAP_PROTOCOL_MESSAGES(ENVMAP_DECODE_CASE)
#undef ENVMAP_DECODE_CASE
  }
  return MessageError{ErrorCode::UnknownMessageType, "unknown message " + type_text};
}

namespace {

// Moves the alternative of a Message into the narrower variant V (Request or Reply).
template <class V>
DecodeResult<V> narrow(DecodeResult<Message> decoded) {
  if (!decoded) return decoded.error();
  return std::visit(
      [](auto&& m) -> DecodeResult<V> {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_constructible_v<V, T>)
          return V(std::forward<decltype(m)>(m));
        else
          return MessageError{ErrorCode::WrongDirection, "unreachable"};  // excluded by the caller
      },
      std::move(decoded).value());
}

}  // namespace

DecodeResult<Request> decode_request(const Frame& frame, const Limits& limits, uint32_t version) {
  if (is_known_message_type(frame.header.type) && !is_request_type(frame.header.type))
    return MessageError{ErrorCode::WrongDirection,
                        std::string(message_type_name(frame.header.message_type())) + " is a reply, not a request"};
  return narrow<Request>(decode_message(frame, limits, version));
}

DecodeResult<Reply> decode_reply(const Frame& frame, const Limits& limits, uint32_t version) {
  if (is_known_message_type(frame.header.type) && is_request_type(frame.header.type))
    return MessageError{ErrorCode::WrongDirection,
                        std::string(message_type_name(frame.header.message_type())) + " is a request, not a reply"};
  return narrow<Reply>(decode_message(frame, limits, version));
}

}  // namespace envmap::protocol
