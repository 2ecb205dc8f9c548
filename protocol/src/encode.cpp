// The encoder: one body writer per message, in the field order of SPEC.md §5.
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "protocol/codec.h"
#include "wire_writer.h"

namespace envmap::protocol {

namespace {

using detail::WireWriter;

template <class E>
void write_list(WireWriter& w, const std::vector<E>& values) {
  for (E v : values) w.enumeration(v);
  w.pad8();
}

void write_body(WireWriter& w, const Hello& m) {
  w.u32(m.min_version);
  w.u32(m.max_version);
  w.u32(static_cast<uint32_t>(m.client_name.size()));
  w.u32(0);  // reserved
  w.text(m.client_name);
  w.pad8();
}

// The four parameter words of select_scene (offset 8): unused words are zero.
struct ParamWriter {
  WireWriter& w;
  void operator()(const UvSphereParams& p) const {
    w.u32(p.rings);
    w.u32(p.segments);
    w.f32(p.radius);
    w.u32(0);
  }
  void operator()(const IcosphereParams& p) const {
    w.u32(p.level);
    w.f32(p.radius);
    w.u32(0);
    w.u32(0);
  }
  void operator()(const TorusParams& p) const {
    w.f32(p.major_radius);
    w.f32(p.minor_radius);
    w.u32(p.major_segments);
    w.u32(p.minor_segments);
  }
  void operator()(const SmoothCubeParams& p) const {
    w.u32(p.subdivisions);
    w.f32(p.half_size);
    w.u32(0);
    w.u32(0);
  }
  void operator()(const MeshId& id) const {
    w.u32(id.index);
    w.u32(id.generation);
    w.u32(0);
    w.u32(0);
  }
};

void write_body(WireWriter& w, const SelectScene& m) {
  // The variant's alternatives are in ObjectKind order, so the index is the wire value.
  w.u32(static_cast<uint32_t>(m.object.index()));
  w.u32(0);  // reserved
  std::visit(ParamWriter{w}, m.object);
  w.enumeration(m.room);
  w.f32(m.room_half_size);
  w.mat4(m.object_transform);
}

void write_body(WireWriter& w, const UploadMesh& m) {
  w.u32(static_cast<uint32_t>(m.positions.size()));
  w.u32(static_cast<uint32_t>(m.indices.size()));
  for (const Vec3f& p : m.positions) w.vec3(p);
  w.pad8();
  for (const Vec3f& n : m.normals) w.vec3(n);
  w.pad8();
  for (uint32_t i : m.indices) w.u32(i);
  w.pad8();
}

void write_body(WireWriter& w, const ReleaseMesh& m) {
  w.u32(m.mesh.index);
  w.u32(m.mesh.generation);
}

void write_body(WireWriter& w, const UploadEnvironment& m) {
  w.enumeration(m.layout);
  w.u32(static_cast<uint32_t>(m.images.size()));
  if (m.exposure_stops) {  // the version 2 layout
    w.f32(*m.exposure_stops);
    w.u32(0);
  }
  for (const EnvironmentImage& image : m.images) {
    w.enumeration(image.format);
    w.u32(image.width);
    w.u32(image.height);
    w.u32(static_cast<uint32_t>(image.data.size()));
  }
  for (const EnvironmentImage& image : m.images) {
    w.bytes(image.data);
    w.pad8();
  }
}

void write_body(WireWriter& w, const Render& m) {
  w.vec3(m.eye);
  w.vec3(m.target);
  w.vec3(m.up);
  w.f32(m.vertical_fov_deg);
  w.u32(m.width);
  w.u32(m.height);
  w.enumeration(m.mode);
  w.boolean(m.box_projection);
  w.enumeration(m.format);
  w.enumeration(m.delivery);
  if (m.quality) {  // the version 3 layout
    w.u32(m.quality->flags);
    w.f32(m.quality->max_direction_error);
    w.enumeration(m.quality->texture_filter);
    w.u32(m.quality->reference_samples);
  }
}

void write_body(WireWriter& w, const GetUvs& m) {
  w.vec3(m.eye);
  w.boolean(m.cull_backfaces);
  w.mat4(m.object_transform);
  w.enumeration(m.uv_kind);
  w.enumeration(m.atlas_layout);
  w.u32(m.face_size);
  w.u32(m.gutter);
  if (m.quality) {  // the version 3 layout
    w.u32(m.quality->flags);
    w.f32(m.quality->max_direction_error);
  }
}

void write_body(WireWriter&, const GetStats&) {}
void write_body(WireWriter& w, const Ping& m) { w.u64(m.payload); }
void write_body(WireWriter& w, const ReleaseFrame& m) { w.u64(m.sequence); }
void write_body(WireWriter&, const GetResources&) {}

void write_body(WireWriter& w, const KeepMesh& m) {
  w.u32(m.mesh.index);
  w.u32(m.mesh.generation);
}
void write_body(WireWriter&, const Ack&) {}

void write_limits(WireWriter& w, const Limits& l) {
  w.u32(l.max_frame_bytes);
  w.u32(l.max_string_bytes);
  w.u32(l.max_image_dimension);
  w.u32(l.max_mesh_vertices);
  w.u32(l.max_mesh_indices);
  w.u32(l.max_scene_triangles);
  w.u32(l.max_uv_vertices);
  w.u32(l.max_uv_indices);
}

void write_body(WireWriter& w, const HelloReply& m) {
  const Capabilities& c = m.capabilities;
  w.u32(m.version);
  w.enumeration(c.active_backend);
  w.u32(static_cast<uint32_t>(c.modes.size()));
  w.u32(static_cast<uint32_t>(c.formats.size()));
  w.u32(static_cast<uint32_t>(c.deliveries.size()));
  w.u32(static_cast<uint32_t>(c.backends.size()));
  w.u32(static_cast<uint32_t>(m.server_description.size()));
  w.u32(0);  // reserved
  write_limits(w, m.limits);
  if (m.version >= 2) {  // the version 2 layout (its own version field says which)
    w.enumeration(c.requested_backend);
    w.u32(static_cast<uint32_t>(c.backend_fallback_reason.size()));
  }
  write_list(w, c.modes);
  write_list(w, c.formats);
  write_list(w, c.deliveries);
  write_list(w, c.backends);
  w.text(m.server_description);
  w.pad8();
  if (m.version >= 2) {
    w.text(c.backend_fallback_reason);
    w.pad8();
  }
}

void write_body(WireWriter& w, const MeshUploaded& m) {
  w.u32(m.mesh.index);
  w.u32(m.mesh.generation);
}

void write_body(WireWriter& w, const GetAtlas& m) {
  w.enumeration(m.format);
  w.enumeration(m.delivery);
  w.u32(m.level);
  w.u32(0);  // reserved
}

void write_body(WireWriter& w, const Subscribe& m) {
  w.u32(m.events);
  w.u32(0);  // reserved
}

void write_body(WireWriter& w, const RenderedFrame& m) {
  w.u32(m.width);
  w.u32(m.height);
  w.enumeration(m.mode);
  w.enumeration(m.format);
  w.enumeration(m.delivery);
  w.u32(0);  // reserved
  w.u64(m.image_size());
  w.u64(m.sequence);
  w.u64(m.timing.queue_ns);
  w.u64(m.timing.uv_ns);
  w.u64(m.timing.render_ns);
  w.u64(m.timing.readback_ns);
  w.u64(m.timing.encode_ns);
  if (m.environment_generation) w.u64(*m.environment_generation);  // the version 2 layout
  if (m.delivery == Delivery::Inline) {
    w.bytes(m.inline_data);
    w.pad8();
  }
}

void write_body(WireWriter& w, const UvBufferReply& m) {
  const AtlasExtent extent = atlas_extent(m.atlas_layout, m.face_size, m.gutter);
  w.u32(static_cast<uint32_t>(m.vertices.size()));
  w.u32(static_cast<uint32_t>(m.indices.size()));
  w.enumeration(m.uv_kind);
  w.enumeration(m.atlas_layout);
  w.u32(m.face_size);
  w.u32(m.gutter);
  w.u32(static_cast<uint32_t>(extent.width));
  w.u32(static_cast<uint32_t>(extent.height));
  for (const FaceRange& f : m.faces) {
    w.u32(f.first_index);
    w.u32(f.index_count);
  }
  const UvCounters& c = m.counters;
  for (uint64_t v : {c.triangles_in, c.culled, c.clipped, c.subdivided, c.triangles_out, c.generate_ns}) w.u64(v);
  if (m.environment_generation) w.u64(*m.environment_generation);  // the version 2 layout
  for (const UvVertex& v : m.vertices) {
    w.vec3(v.position);
    w.vec3(v.normal);
    w.vec2(v.uv);
    w.vec3(v.uvq);
    w.u32(v.face);
  }
  for (uint32_t i : m.indices) w.u32(i);
  w.pad8();
}

void write_stats_counter(WireWriter& w, std::string_view name, uint64_t value) {
  std::array<uint8_t, kStatsNameBytes> field{};  // NUL-padded; validate() checked the length
  std::copy(name.begin(), name.begin() + static_cast<std::ptrdiff_t>(std::min(name.size(), field.size() - 1)),
            field.begin());
  w.bytes(field);
  w.u64(value);
}

void write_body(WireWriter& w, const StatsReply& m) {
  if (!m.counter_list) {  // the version 1 and 2 layout
    for (const StatsField& f : kStatsFields) w.u64(m.*f.member);
    return;
  }
  w.u32(static_cast<uint32_t>(kStatsFields.size() + m.more.size()));
  w.u32(0);
  for (const StatsField& f : kStatsFields) write_stats_counter(w, f.name, m.*f.member);
  for (const StatsCounter& c : m.more) write_stats_counter(w, c.name, c.value);
}

void write_body(WireWriter& w, const Pong& m) { w.u64(m.payload); }

void write_body(WireWriter& w, const ResourcesReply& m) {
  for (uint64_t v : {m.memory_budget, m.memory_used, m.memory_peak, m.meshes_bytes, m.scene_bytes, m.input_bytes,
                     m.output_bytes, m.memfd_bytes, m.work_bytes, m.over_budget_refusals, m.jobs_cancelled})
    w.u64(v);
  for (uint32_t v :
       {m.clients_connected, m.max_clients, m.peer_connections, m.max_connections_per_peer, m.connection_meshes,
        m.max_meshes_per_peer, m.memfd_frames_in_flight, m.max_memfd_frames, m.hello_timeout_ms, m.idle_timeout_ms})
    w.u32(v);
}

void write_body(WireWriter& w, const AtlasReply& m) {
  const AtlasExtent extent = m.extent();
  w.u32(static_cast<uint32_t>(extent.width));
  w.u32(static_cast<uint32_t>(extent.height));
  w.enumeration(m.atlas_layout);
  w.u32(m.face_size);
  w.u32(m.gutter);
  w.enumeration(m.format);
  w.enumeration(m.delivery);
  w.u32(m.level);
  w.u64(m.image_size());
  w.u64(m.environment_generation);
  w.u64(m.sequence);
  w.u64(m.encode_ns);
  if (m.delivery == Delivery::Inline) {
    w.bytes(m.inline_data);
    w.pad8();
  }
}

void write_body(WireWriter& w, const Event& m) {
  w.enumeration(m.kind);
  w.u32(m.faces);
  w.u64(m.generation);
}

void write_body(WireWriter& w, const ErrorReply& m) {
  w.enumeration(m.code);
  w.u32(m.failed_type);
  w.u32(static_cast<uint32_t>(m.message.size()));
  w.u32(0);  // reserved
  w.text(m.message);
  w.pad8();
}

template <class T>
uint32_t header_flags(const T& message) {
  if constexpr (std::is_same_v<T, RenderedFrame> || std::is_same_v<T, AtlasReply>) {
    if (message.delivery == Delivery::Memfd) return kFlagFdAttached;
  }
  (void)message;
  return 0;
}

// A count written as u32 above must fit; so must the body length. Past that, the frame cannot exist.
constexpr uint64_t kMaxEncodableBody = std::numeric_limits<uint32_t>::max() & ~uint64_t{kBodyAlignment - 1};

}  // namespace

template <MessageStruct T>
void encode_append(const T& message, uint64_t request_id, std::vector<uint8_t>& out) {
  const size_t frame_start = out.size();
  FrameHeader header;
  header.type = static_cast<uint16_t>(message_type_of<T>());
  header.flags = header_flags(message);
  header.request_id = request_id;
  append_header(header, out);  // body_length patched below, once known

  WireWriter writer(out);
  write_body(writer, message);
  const uint64_t body_size = writer.body_size();
  if (body_size > kMaxEncodableBody) {
    out.resize(frame_start);
    throw std::length_error("envmap protocol: " + std::string(message_type_name(message_type_of<T>())) + " body of " +
                            std::to_string(body_size) + " bytes does not fit a frame");
  }
  // body_length is the u32 at header offset 12.
  for (size_t i = 0; i < 4; ++i) out[frame_start + 12 + i] = static_cast<uint8_t>(body_size >> (8 * i));
}

void encode_append(const Message& message, uint64_t request_id, std::vector<uint8_t>& out) {
  std::visit([&](const auto& m) { encode_append(m, request_id, out); }, message);
}

std::vector<uint8_t> encode(const Message& message, uint64_t request_id) {
  std::vector<uint8_t> out;
  encode_append(message, request_id, out);
  return out;
}

#define ENVMAP_INSTANTIATE_ENCODE(Enumerator, value, wire, T, since) \
  template void encode_append<T>(const T&, uint64_t, std::vector<uint8_t>&);
ENVMAP_PROTOCOL_MESSAGES(ENVMAP_INSTANTIATE_ENCODE)
#undef ENVMAP_INSTANTIATE_ENCODE

}  // namespace envmap::protocol
