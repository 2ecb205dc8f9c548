// The decoder: one body parser per message, in the field order of SPEC.md §5, then the field rules
// of validate(). A parser checks each count against its limit and against the bytes left, in 64-bit
// arithmetic, before it allocates for the count.
#include <string>
#include <variant>

#include "field_codec.h"
#include "protocol/codec.h"
#include "wire_reader.h"
#include "wire_writer.h"

namespace envmap::protocol {

namespace {

using detail::align8;
using detail::checked_mul;
using detail::WireReader;
using detail::WireWriter;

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

// An array of `count` elements of `elem_size` bytes each, read by `read_one` (a WireReader member)
// and padded to 8 bytes; empty when the body is too short for it.
template <class T>
std::vector<T> read_array(WireReader& r, uint32_t count, uint64_t elem_size, T (WireReader::*read_one)(),
                          std::string_view field) {
  std::vector<T> out;
  if (!has_array(r, count, elem_size, field)) return out;
  out.resize(count);
  for (T& v : out) v = (r.*read_one)();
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

// A schema'd message's fixed fields (field_codec.h) and what the wire derives, for its tail parser.
template <class M>
struct Head {
  M message{};
  typename detail::Schema<M>::Derived derived{};
};
template <class M>
Head<M> read_head(WireReader& r, uint32_t version) {
  Head<M> head;
  detail::read_fields(r, head.message, head.derived, version);
  return head;
}
// The parser of each message type is the parse overload for its Tag: this one for a message that is
// its fixed fields alone, the ones below for the messages with a tail or without a field schema.
template <class M>
struct Tag {};
template <detail::HasSchema M>
M parse(Tag<M>, WireReader& r, const Limits&, uint32_t version) {
  return read_head<M>(r, version).message;
}

Hello parse(Tag<Hello>, WireReader& r, const Limits& limits, uint32_t version) {
  auto [m, d] = read_head<Hello>(r, version);
  m.client_name = read_string(r, d.client_name_length, limits, "client_name");
  return m;
}

// The object whose kind is the variant's alternative `I` or later, read from its parameter words.
template <size_t I = 0>
SceneObject read_object(WireReader& r, size_t kind, uint32_t version) {
  if constexpr (I < std::variant_size_v<SceneObject>) {
    if (kind == I) return read_head<std::variant_alternative_t<I, SceneObject>>(r, version).message;
    return read_object<I + 1>(r, kind, version);
  } else {
    return SceneObject{};  // unreachable: the kind was checked against kObjectKindCount
  }
}

// The four parameter words mean what the kind's schema says; its unused words are reserved.
SelectScene parse(Tag<SelectScene>, WireReader& r, const Limits&, uint32_t version) {
  auto [m, d] = read_head<SelectScene>(r, version);
  if (!r.ok()) return m;
  // The words as the wire had them, to be read again by the kind's schema.
  std::vector<uint8_t> bytes;
  WireWriter w(bytes);
  for (uint32_t word : d.params) w.u32(word);
  WireReader words(bytes, r.message_name());
  m.object = read_object(words, static_cast<size_t>(d.object_kind), version);
  if (!words.ok()) r.adopt(words.error());
  return m;
}

UploadMesh parse(Tag<UploadMesh>, WireReader& r, const Limits& limits, uint32_t version) {
  auto [m, d] = read_head<UploadMesh>(r, version);
  const uint32_t vertex_count = d.vertex_count;
  const uint32_t index_count = d.index_count;
  if (!check_count(r, vertex_count, limits.max_mesh_vertices, "vertex_count", "max_mesh_vertices")) return m;
  if (!check_count(r, index_count, limits.max_mesh_indices, "index_count", "max_mesh_indices")) return m;
  // All three arrays must be there before any is allocated.
  const uint64_t needed = 2 * align8(uint64_t{vertex_count} * 12) + align8(uint64_t{index_count} * 4);
  if (!r.has(needed, "positions, normals and indices")) return m;
  m.positions = read_array(r, vertex_count, 12, &WireReader::vec3, "positions");
  m.normals = read_array(r, vertex_count, 12, &WireReader::vec3, "normals");
  m.indices = read_array(r, index_count, 4, &WireReader::u32, "indices");
  return m;
}

// Image sizes are checked by validate(), against the data then in hand. Version 2 adds the exposure
// (and a reserved word) after image_count, and the HDR formats.
UploadEnvironment parse(Tag<UploadEnvironment>, WireReader& r, const Limits&, uint32_t version) {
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

// Version 3 adds the request's refinement after gutter (SPEC.md §5.8).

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

HelloReply parse(Tag<HelloReply>, WireReader& r, const Limits& limits, uint32_t) {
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

// frame and atlas: byte_length bytes of image inline, or none with memfd delivery (the image is in
// the fd that comes with the frame, SPEC.md §6).
template <class M>
void read_image_tail(WireReader& r, uint64_t byte_length, const Limits& limits, M& m) {
  if (!check_count(r, byte_length, limits.max_frame_bytes, "byte_length", "max_frame_bytes")) return;
  if (m.delivery == Delivery::Memfd) {
    m.memfd_size = byte_length;
    return;
  }
  const std::span<const uint8_t> data = r.bytes(byte_length, "inline image");
  m.inline_data.assign(data.begin(), data.end());
  r.pad8("inline image");
}

RenderedFrame parse(Tag<RenderedFrame>, WireReader& r, const Limits& limits, uint32_t version) {
  auto [m, d] = read_head<RenderedFrame>(r, version);
  read_image_tail(r, d.byte_length, limits, m);
  return m;
}

UvBufferReply parse(Tag<UvBufferReply>, WireReader& r, const Limits& limits, uint32_t version) {
  auto [m, d] = read_head<UvBufferReply>(r, version);
  if (!r.ok()) return m;
  // The atlas size is redundant on the wire (a client need not know the layout rules); it must agree.
  const AtlasExtent extent = atlas_extent(m.atlas_layout, m.face_size, m.gutter);
  if (extent.width != d.atlas_width || extent.height != d.atlas_height) {
    r.fail(ErrorCode::InvalidField, "atlas size " + std::to_string(d.atlas_width) + "x" +
                                        std::to_string(d.atlas_height) + " disagrees with its layout (" +
                                        std::to_string(extent.width) + "x" + std::to_string(extent.height) + ")");
    return m;
  }
  if (!check_count(r, d.vertex_count, limits.max_uv_vertices, "vertex_count", "max_uv_vertices")) return m;
  if (!check_count(r, d.index_count, limits.max_uv_indices, "index_count", "max_uv_indices")) return m;
  if (!r.has(uint64_t{d.vertex_count} * 48 + align8(uint64_t{d.index_count} * 4), "vertices and indices")) return m;
  m.vertices.resize(d.vertex_count);
  for (UvVertex& v : m.vertices) {
    v.position = r.vec3();
    v.normal = r.vec3();
    v.uv = r.vec2();
    v.uvq = r.vec3();
    v.face = r.u32();
  }
  m.indices = read_array(r, d.index_count, 4, &WireReader::u32, "indices");
  return m;
}

// Version 3: a count, a reserved word, then the counters (a NUL-padded name, a u64): the thirteen
// named fields first, by their names and in their order (one encoding per reply: the encoder writes
// them so, and the decoder accepts nothing else), then the rest, whose names validate() checks.
StatsReply parse(Tag<StatsReply>, WireReader& r, const Limits&, uint32_t version) {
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

AtlasReply parse(Tag<AtlasReply>, WireReader& r, const Limits& limits, uint32_t version) {
  auto [m, d] = read_head<AtlasReply>(r, version);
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
  if (extent.width != d.width || extent.height != d.height) {
    r.fail(ErrorCode::InvalidField, "atlas size " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                                        " disagrees with its layout (" + std::to_string(extent.width) + "x" +
                                        std::to_string(extent.height) + ")");
    return m;
  }
  read_image_tail(r, d.byte_length, limits, m);
  return m;
}

ErrorReply parse(Tag<ErrorReply>, WireReader& r, const Limits& limits, uint32_t version) {
  auto [m, d] = read_head<ErrorReply>(r, version);
  if (r.ok() && !is_known_error_code(d.code))
    r.fail(ErrorCode::InvalidField, "code " + std::to_string(d.code) + " is unknown");
  if (r.ok() && d.failed_type > 0xFFFF)
    r.fail(ErrorCode::InvalidField, "failed_type " + std::to_string(d.failed_type) + " is not a u16 value");
  m.code = static_cast<ErrorCode>(d.code);
  m.failed_type = static_cast<uint16_t>(d.failed_type);
  m.message = read_string(r, d.message_length, limits, "message");
  return m;
}

std::string hex16(uint16_t value) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s = "0x";
  for (int shift = 12; shift >= 0; shift -= 4) s += kHex[(value >> shift) & 0xF];
  return s;
}

// Parses the body of one message type (its parse overload), then applies validate(): the whole
// per-type pipeline.
template <class T>
DecodeResult<Message> decode_body(const FrameHeader& header, std::span<const uint8_t> body, const Limits& limits,
                                  uint32_t version) {
  WireReader reader(body, message_type_name(message_type_of<T>()));
  T message = parse(Tag<T>{}, reader, limits, version);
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
  case MessageType::Enumerator: return decode_body<Struct>(header, body, limits, version);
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
