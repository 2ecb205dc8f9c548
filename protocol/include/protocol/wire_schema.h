// The fixed fields of each message body, as SPEC.md §5's tables list them: name, wire type, offset
// and the version that appended the field. This is the runtime view of the one field schema the codec
// is driven by (src/message_schema.h): the encoder writes these fields and the decoder reads them from
// it, spec_tables_test checks it row by row against SPEC.md, and `envmap_protocol_dump --wire-schema`
// prints it for the Python client's layer (client/python/envmapd_client/_wire_schema.json, generated
// from it and checked by a test).
//
// Three messages have no field schema, because their fixed part is not a flat list of fields:
// upload_environment (a record per image), hello_reply (a version-dependent head before four lists)
// and stats (a name/value list on version 3). Their codecs are written out in encode.cpp and
// decode.cpp. select_scene's schema lists its four parameter words as u32s; what they hold depends on
// object_kind (SPEC.md §5.2's second table, a schema per kind in src/message_schema.h).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "protocol/frame.h"

namespace envmap::protocol {

enum class WireType : uint8_t {
  U32,
  U64,
  F32,
  Bool,      // a u32 that is 0 or 1
  Enum,      // a u32 below the enumeration's count
  Vec2,      // 2 x f32
  Vec3,      // 3 x f32
  Mat4,      // 16 x f32, column-major
  Reserved,  // a u32 that must be 0
};

// Bytes on the wire: 4, 8, 4, 4, 4, 8, 12, 64, 4.
uint32_t wire_type_size(WireType type);
// The name in SPEC.md's type column: "u32", "u64", "f32", "bool", "enum", "vec2", "vec3", "mat4"; a
// reserved word is a "u32" named reserved.
std::string_view wire_type_name(WireType type);

struct WireField {
  std::string_view name;  // as SPEC.md's field column: "eye", "quality_flags", "faces[0].first_index"
  WireType type;
  uint32_t offset;  // from the start of the body
  uint32_t since;   // 0: in every layout of the message; N: appended by protocol version N
};

// The message's fixed fields in wire order, or an empty span for a message without a field schema
// (has_wire_schema false) or with an empty body.
std::span<const WireField> wire_fields(MessageType type);
bool has_wire_schema(MessageType type);
// The bytes of the fixed part at a protocol version: the fields whose `since` is 0 or at most version.
uint32_t fixed_body_size(MessageType type, uint32_t version);

}  // namespace envmap::protocol
