// Writes and reads a message's fixed fields by its schema (message_schema.h), and lists them for the
// runtime view (wire_schema.h). Private to the library.
//
// What a field's wire type asks of its value is checked here, once for every message: a bool is 0 or
// 1, an enum below its count, a reserved word 0 (the decoder's error names the field). Ranges that
// depend on the limits or on other fields are validate.cpp's.
#pragma once

#include <tuple>
#include <type_traits>
#include <vector>

#include "message_schema.h"
#include "wire_reader.h"
#include "wire_writer.h"

namespace envmap::protocol::detail {

// How many values each wire enumeration has (SPEC.md §5's enumeration table).
constexpr uint32_t enum_value_count(RenderMode) { return kRenderModeCount; }
constexpr uint32_t enum_value_count(ImageFormat) { return kImageFormatCount; }
constexpr uint32_t enum_value_count(Delivery) { return kDeliveryCount; }
constexpr uint32_t enum_value_count(UvKind) { return kUvKindCount; }
constexpr uint32_t enum_value_count(AtlasLayout) { return kAtlasLayoutCount; }
constexpr uint32_t enum_value_count(TextureFilter) { return kTextureFilterCount; }
constexpr uint32_t enum_value_count(QualityPreset) { return kQualityPresetCount; }
constexpr uint32_t enum_value_count(Projection) { return kProjectionCount; }
constexpr uint32_t enum_value_count(EventKind) { return kEventKindCount; }
constexpr uint32_t enum_value_count(ObjectKind) { return kObjectKindCount; }
constexpr uint32_t enum_value_count(RoomKind) { return kRoomKindCount; }

template <class M, class F>
void write_field(WireWriter& w, const M& m, const typename Schema<M>::Derived& d, const F& f) {
  if (f.since != 0 && !Schema<M>::has(m, f.since)) return;
  if constexpr (F::type == WireType::Reserved) {
    w.u32(0);
  } else {
    const auto& v = f.get(m, d);
    if constexpr (F::type == WireType::U32) w.u32(v);
    if constexpr (F::type == WireType::U64) w.u64(v);
    if constexpr (F::type == WireType::F32) w.f32(v);
    if constexpr (F::type == WireType::Bool) w.boolean(v);
    if constexpr (F::type == WireType::Enum) w.enumeration(v);
    if constexpr (F::type == WireType::Vec2) w.vec2(v);
    if constexpr (F::type == WireType::Vec3) w.vec3(v);
    if constexpr (F::type == WireType::Mat4) w.mat4(v);
  }
}

template <class M>
void write_fields(WireWriter& w, const M& m, const typename Schema<M>::Derived& d) {
  std::apply([&](const auto&... f) { (write_field(w, m, d, f), ...); }, Schema<M>::fields);
}

// `version` is the connection's: fields appended by a later version are not in its layout.
template <class M, class F>
void read_field(WireReader& r, M& m, typename Schema<M>::Derived& d, const F& f, uint32_t version) {
  if (f.since > version) return;
  if (f.since != 0) Schema<M>::open(m, f.since);
  if constexpr (F::type == WireType::Reserved) {
    r.reserved_u32(f.name);
  } else {
    auto& v = f.get(m, d);
    using V = std::remove_cvref_t<decltype(v)>;
    if constexpr (F::type == WireType::U32) v = r.u32();
    if constexpr (F::type == WireType::U64) v = r.u64();
    if constexpr (F::type == WireType::F32) v = r.f32();
    if constexpr (F::type == WireType::Bool) v = r.boolean(f.name);
    if constexpr (F::type == WireType::Enum) v = r.enumeration<V>(f.name, enum_value_count(V{}));
    if constexpr (F::type == WireType::Vec2) v = r.vec2();
    if constexpr (F::type == WireType::Vec3) v = r.vec3();
    if constexpr (F::type == WireType::Mat4) v = r.mat4();
  }
}

template <class M>
void read_fields(WireReader& r, M& m, typename Schema<M>::Derived& d, uint32_t version) {
  std::apply([&](const auto&... f) { (read_field(r, m, d, f, version), ...); }, Schema<M>::fields);
}

// The schema's fields with their offsets, for wire_schema.h.
template <class M>
std::vector<WireField> describe_fields() {
  std::vector<WireField> out;
  uint32_t offset = 0;
  std::apply(
      [&](const auto&... f) {
        ((out.push_back({f.name, std::remove_cvref_t<decltype(f)>::type, offset, f.since}),
          offset += wire_type_size(std::remove_cvref_t<decltype(f)>::type)),
         ...);
      },
      Schema<M>::fields);
  return out;
}

}  // namespace envmap::protocol::detail
