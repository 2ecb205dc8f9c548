// The runtime view of the field schema (wire_schema.h), listed from message_schema.h's tables once.
#include "protocol/wire_schema.h"

#include <array>
#include <vector>

#include "field_codec.h"

namespace envmap::protocol {

uint32_t wire_type_size(WireType type) {
  switch (type) {
    case WireType::U64:
    case WireType::Vec2: return 8;
    case WireType::Vec3: return 12;
    case WireType::Mat4: return 64;
    case WireType::U32:
    case WireType::F32:
    case WireType::Bool:
    case WireType::Enum:
    case WireType::Reserved: return 4;
  }
  return 0;
}

std::string_view wire_type_name(WireType type) {
  switch (type) {
    case WireType::U32:
    case WireType::Reserved: return "u32";
    case WireType::U64: return "u64";
    case WireType::F32: return "f32";
    case WireType::Bool: return "bool";
    case WireType::Enum: return "enum";
    case WireType::Vec2: return "vec2";
    case WireType::Vec3: return "vec3";
    case WireType::Mat4: return "mat4";
  }
  return "?";
}

namespace {

struct Described {
  bool has_schema = false;
  std::vector<WireField> fields;
};

template <class M>
Described describe() {
  if constexpr (detail::HasSchema<M>)
    return {true, detail::describe_fields<M>()};
  else
    return {};
}

// Indexed by the message's position in message_table.h.
const std::vector<std::pair<MessageType, Described>>& all_described() {
  static const std::vector<std::pair<MessageType, Described>> table = {
#define ENVMAP_DESCRIBE(Enumerator, value, wire, Struct, since) {MessageType::Enumerator, describe<Struct>()},
      ENVMAP_PROTOCOL_MESSAGES(ENVMAP_DESCRIBE)
#undef ENVMAP_DESCRIBE
  };
  return table;
}

const Described* find(MessageType type) {
  for (const auto& [t, d] : all_described())
    if (t == type) return &d;
  return nullptr;
}

}  // namespace

std::span<const WireField> wire_fields(MessageType type) {
  const Described* d = find(type);
  return d ? std::span<const WireField>(d->fields) : std::span<const WireField>();
}

bool has_wire_schema(MessageType type) {
  const Described* d = find(type);
  return d && d->has_schema;
}

uint32_t fixed_body_size(MessageType type, uint32_t version) {
  uint32_t size = 0;
  for (const WireField& f : wire_fields(type))
    if (f.since <= version) size += wire_type_size(f.type);
  return size;
}

}  // namespace envmap::protocol
