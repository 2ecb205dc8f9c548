// The encoder: one body writer per message, in the field order of SPEC.md §5.
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "field_codec.h"
#include "protocol/codec.h"
#include "wire_reader.h"
#include "wire_writer.h"

namespace envmap::protocol {

namespace detail {

// The object's parameter words: the kind's fields written by its schema, read back as four u32s.
Schema<SelectScene>::Derived Schema<SelectScene>::derive(const SelectScene& m) {
  Derived d;
  // The variant's alternatives are in ObjectKind order, so the index is the wire value.
  d.object_kind = static_cast<ObjectKind>(m.object.index());
  std::vector<uint8_t> bytes;
  WireWriter w(bytes);
  std::visit([&](const auto& params) { write_fields(w, params, NoDerived{}); }, m.object);
  WireReader words(bytes, "select_scene");
  for (uint32_t& word : d.params) word = words.u32();
  return d;
}

}  // namespace detail

namespace {

using detail::WireWriter;

template <class E>
void write_list(WireWriter& w, const std::vector<E>& values) {
  for (E v : values) w.enumeration(v);
  w.pad8();
}

// ---- Messages with a field schema: the fields, then the tail sections (SPEC.md §5) ----------------

void write_tail(WireWriter& w, const Hello& m) {
  w.text(m.client_name);
  w.pad8();
}

void write_tail(WireWriter& w, const UploadMesh& m) {
  for (const Vec3f& p : m.positions) w.vec3(p);
  w.pad8();
  for (const Vec3f& n : m.normals) w.vec3(n);
  w.pad8();
  for (uint32_t i : m.indices) w.u32(i);
  w.pad8();
}

// frame and atlas: the image follows inline, or is in the fd that comes with the frame.
void write_image_tail(WireWriter& w, Delivery delivery, const std::vector<uint8_t>& inline_data) {
  if (delivery == Delivery::Inline) {
    w.bytes(inline_data);
    w.pad8();
  }
}
void write_tail(WireWriter& w, const RenderedFrame& m) { write_image_tail(w, m.delivery, m.inline_data); }

void write_tail(WireWriter& w, const UvBufferReply& m) {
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

void write_tail(WireWriter& w, const AtlasReply& m) { write_image_tail(w, m.delivery, m.inline_data); }

void write_tail(WireWriter& w, const ErrorReply& m) {
  w.text(m.message);
  w.pad8();
}

// The rest have no tail.
template <class M>
void write_tail(WireWriter&, const M&) {}

template <detail::HasSchema M>
void write_body(WireWriter& w, const M& m) {
  detail::write_fields(w, m, detail::Schema<M>::derive(m));
  write_tail(w, m);
}

// ---- Messages without one (wire_schema.h says why) ------------------------------------------------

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
