// The field schema of the wire format: for each message with a flat fixed part, its fields in wire
// order (SPEC.md §5), each with its SPEC name, wire type, the version that appended it, and where its
// value lives. Private to the library; wire_schema.h is its public, runtime view.
//
// The encoder (encode.cpp), the decoder (decode.cpp) and the runtime view (wire_schema.cpp) are all
// expanded from these tables by field_codec.h, so adding a field to a message is: the struct member
// in messages.h, one row here, its rule in validate.cpp, its row in SPEC.md (spec_tables_test fails
// until it is there), the regenerated Python table (a test fails until it is) and the Python
// client's code that fills the field (its encoder refuses a field it is not given). No other C++
// code writes or reads the field; the request body ceilings follow from the schema too.
//
// A field's value is where `get(message, derived)` says: a member of the message, or a member of the
// schema's Derived struct for what the wire carries but the struct derives (counts, byte lengths,
// the atlas size): the encoder fills Derived from the message (derive), and the decoder reads it
// there for the message's own parser to check and use. A field with `since` N > 0 is in the layout
// only from version N: encoded when the message holds it (has), decoded on a connection of version
// N or later (open makes room for it first). A message has at most two such version steps, each an
// optional member (OptionalStep, OptionalSteps).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <tuple>

#include "protocol/messages.h"
#include "protocol/wire_schema.h"

namespace envmap::protocol::detail {

template <WireType kType, class Get>
struct Field {
  static constexpr WireType type = kType;
  std::string_view name;
  uint32_t since;
  Get get;  // (message&, derived&) -> the value (unused for Reserved)
};

template <WireType kType, class Get>
constexpr Field<kType, Get> field(std::string_view name, uint32_t since, Get get) {
  return {name, since, get};
}

// A field of every layout, appended by version `since`, derived on the wire, reserved.
#define ENVMAP_FIELD(type, name, expr) ENVMAP_FIELD_SINCE(0, type, name, expr)
#define ENVMAP_FIELD_SINCE(since, type, name, expr)                      \
  ::envmap::protocol::detail::field<::envmap::protocol::WireType::type>( \
      name, since, [](auto& m, [[maybe_unused]] auto& d) -> auto& { return m.expr; })
#define ENVMAP_DERIVED(type, name, member)                               \
  ::envmap::protocol::detail::field<::envmap::protocol::WireType::type>( \
      name, 0, []([[maybe_unused]] auto& m, auto& d) -> auto& { return d.member; })
#define ENVMAP_RESERVED(name) ENVMAP_RESERVED_SINCE(0, name)
#define ENVMAP_RESERVED_SINCE(since, name) \
  ::envmap::protocol::detail::field<::envmap::protocol::WireType::Reserved>(name, since, [](auto&, auto&) {})

// The version step and the derived values, in parts a schema inherits. OneLayout: every version lays
// the message out alike.
struct OneLayout {
  template <class M>
  static bool has(const M&, uint32_t) {
    return true;
  }
  template <class M>
  static void open(M&, uint32_t) {}
};
// For a message whose version step is an optional member (Render::quality, the environment
// generation of frame and uv_buffer): present when set, made room for by emplacing it.
template <auto kMember>
struct OptionalStep {
  template <class M>
  static bool has(const M& m, uint32_t) {
    return (m.*kMember).has_value();
  }
  template <class M>
  static void open(M& m, uint32_t) {
    if (!(m.*kMember)) (m.*kMember).emplace();
  }
};
// For a message with two version steps, each an optional member (render and get_uvs: the version 3
// quality, then version 4's preset): the later is encoded only with the earlier, whose fields come
// first on the wire.
template <uint32_t kFirstVersion, auto kFirst, auto kSecond>
struct OptionalSteps {
  template <class M>
  static bool has(const M& m, uint32_t since) {
    return since == kFirstVersion ? (m.*kFirst).has_value() : (m.*kFirst).has_value() && (m.*kSecond).has_value();
  }
  template <class M>
  static void open(M& m, uint32_t since) {
    if (since == kFirstVersion) {
      if (!(m.*kFirst)) (m.*kFirst).emplace();
    } else if (!(m.*kSecond)) {
      (m.*kSecond).emplace();
    }
  }
};
// NothingDerived: every field is the message's own.
struct NoDerived {};
struct NothingDerived {
  using Derived = NoDerived;
  template <class M>
  static NoDerived derive(const M&) {
    return {};
  }
};
// A message of one layout that derives nothing: its fields are all there is to it.
struct Plain : OneLayout, NothingDerived {};

// Undefined: the message has no field schema (wire_schema.h says which and why).
template <class M>
struct Schema;

// Bodies several messages share: nothing (get_stats, get_resources, ack), a mesh id (release_mesh,
// keep_mesh, mesh_uploaded: SPEC.md §5.4), a payload (ping, pong).
struct EmptyBody : Plain {
  static constexpr auto fields = std::make_tuple();
};
struct MeshIdBody : Plain {
  static constexpr auto fields =
      std::make_tuple(ENVMAP_FIELD(U32, "index", mesh.index), ENVMAP_FIELD(U32, "generation", mesh.generation));
};
struct PayloadBody : Plain {
  static constexpr auto fields = std::make_tuple(ENVMAP_FIELD(U64, "payload", payload));
};

// ---- Requests -------------------------------------------------------------------------------------

template <>
struct Schema<Hello> : OneLayout {
  struct Derived {
    uint32_t client_name_length = 0;
  };
  static Derived derive(const Hello& m) { return {static_cast<uint32_t>(m.client_name.size())}; }
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_FIELD(U32, "min_version", min_version), ENVMAP_FIELD(U32, "max_version", max_version),
      ENVMAP_DERIVED(U32, "client_name_length", client_name_length), ENVMAP_RESERVED("reserved"));
};

// select_scene's four parameter words, by object kind (SPEC.md §5.2's second table): each kind's own
// fields, its unused words reserved. The message's schema carries them as four derived words.
template <>
struct Schema<UvSphereParams> : Plain {
  static constexpr auto fields =
      std::make_tuple(ENVMAP_FIELD(U32, "rings", rings), ENVMAP_FIELD(U32, "segments", segments),
                      ENVMAP_FIELD(F32, "radius", radius), ENVMAP_RESERVED("params[3]"));
};
template <>
struct Schema<IcosphereParams> : Plain {
  static constexpr auto fields = std::make_tuple(ENVMAP_FIELD(U32, "level", level), ENVMAP_FIELD(F32, "radius", radius),
                                                 ENVMAP_RESERVED("params[2]"), ENVMAP_RESERVED("params[3]"));
};
template <>
struct Schema<TorusParams> : Plain {
  static constexpr auto fields = std::make_tuple(
      ENVMAP_FIELD(F32, "major_radius", major_radius), ENVMAP_FIELD(F32, "minor_radius", minor_radius),
      ENVMAP_FIELD(U32, "major_segments", major_segments), ENVMAP_FIELD(U32, "minor_segments", minor_segments));
};
template <>
struct Schema<SmoothCubeParams> : Plain {
  static constexpr auto fields =
      std::make_tuple(ENVMAP_FIELD(U32, "subdivisions", subdivisions), ENVMAP_FIELD(F32, "half_size", half_size),
                      ENVMAP_RESERVED("params[2]"), ENVMAP_RESERVED("params[3]"));
};
template <>
struct Schema<MeshId> : Plain {
  static constexpr auto fields =
      std::make_tuple(ENVMAP_FIELD(U32, "index", index), ENVMAP_FIELD(U32, "generation", generation),
                      ENVMAP_RESERVED("params[2]"), ENVMAP_RESERVED("params[3]"));
};

// The object's parameters travel as four words whose meaning the kind picks: the codec writes and
// reads them with the kind's schema above (encode.cpp, decode.cpp).
template <>
struct Schema<SelectScene> : OneLayout {
  struct Derived {
    ObjectKind object_kind = ObjectKind::UvSphere;
    std::array<uint32_t, 4> params{};
  };
  static Derived derive(const SelectScene& m);     // encode.cpp
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_DERIVED(Enum, "object_kind", object_kind), ENVMAP_RESERVED("reserved"),
      ENVMAP_DERIVED(U32, "params[0]", params[0]), ENVMAP_DERIVED(U32, "params[1]", params[1]),
      ENVMAP_DERIVED(U32, "params[2]", params[2]), ENVMAP_DERIVED(U32, "params[3]", params[3]),
      ENVMAP_FIELD(Enum, "room", room), ENVMAP_FIELD(F32, "room_half_size", room_half_size),
      ENVMAP_FIELD(Mat4, "object_transform", object_transform));
};

template <>
struct Schema<UploadMesh> : OneLayout {
  struct Derived {
    uint32_t vertex_count = 0;
    uint32_t index_count = 0;
  };
  static Derived derive(const UploadMesh& m) {
    return {static_cast<uint32_t>(m.positions.size()), static_cast<uint32_t>(m.indices.size())};
  }
  static constexpr auto fields = std::make_tuple(ENVMAP_DERIVED(U32, "vertex_count", vertex_count),
                                                 ENVMAP_DERIVED(U32, "index_count", index_count));
};

// Version 3 appends the request's quality, version 4 its preset, projection and samples (SPEC.md §5.6).
template <>
struct Schema<Render> : OptionalSteps<3, &Render::quality, &Render::preset_quality>, NothingDerived {
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_FIELD(Vec3, "eye", eye), ENVMAP_FIELD(Vec3, "target", target), ENVMAP_FIELD(Vec3, "up", up),
      ENVMAP_FIELD(F32, "vertical_fov_deg", vertical_fov_deg), ENVMAP_FIELD(U32, "width", width),
      ENVMAP_FIELD(U32, "height", height), ENVMAP_FIELD(Enum, "mode", mode),
      ENVMAP_FIELD(Bool, "box_projection", box_projection), ENVMAP_FIELD(Enum, "format", format),
      ENVMAP_FIELD(Enum, "delivery", delivery),  //
      ENVMAP_FIELD_SINCE(3, U32, "quality_flags", quality->flags),
      ENVMAP_FIELD_SINCE(3, F32, "max_direction_error", quality->max_direction_error),
      ENVMAP_FIELD_SINCE(3, Enum, "texture_filter", quality->texture_filter),
      ENVMAP_FIELD_SINCE(3, U32, "reference_samples", quality->reference_samples),
      ENVMAP_FIELD_SINCE(4, Enum, "quality_preset", preset_quality->preset),
      ENVMAP_FIELD_SINCE(4, Enum, "projection", preset_quality->projection),
      ENVMAP_FIELD_SINCE(4, U32, "samples_per_axis", preset_quality->samples_per_axis),
      ENVMAP_RESERVED_SINCE(4, "reserved"));
};

// Version 3 appends the request's refinement, version 4 its preset and projection (SPEC.md §5.8).
template <>
struct Schema<GetUvs> : OptionalSteps<3, &GetUvs::quality, &GetUvs::preset_quality>, NothingDerived {
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_FIELD(Vec3, "eye", eye), ENVMAP_FIELD(Bool, "cull_backfaces", cull_backfaces),
      ENVMAP_FIELD(Mat4, "object_transform", object_transform), ENVMAP_FIELD(Enum, "uv_kind", uv_kind),
      ENVMAP_FIELD(Enum, "atlas_layout", atlas_layout), ENVMAP_FIELD(U32, "face_size", face_size),
      ENVMAP_FIELD(U32, "gutter", gutter),  //
      ENVMAP_FIELD_SINCE(3, U32, "quality_flags", quality->flags),
      ENVMAP_FIELD_SINCE(3, F32, "max_direction_error", quality->max_direction_error),
      ENVMAP_FIELD_SINCE(4, Enum, "quality_preset", preset_quality->preset),
      ENVMAP_FIELD_SINCE(4, Enum, "projection", preset_quality->projection));
};

template <>
struct Schema<GetStats> : EmptyBody {};

template <>
struct Schema<Ping> : PayloadBody {};

template <>
struct Schema<ReleaseMesh> : MeshIdBody {};

template <>
struct Schema<ReleaseFrame> : Plain {
  static constexpr auto fields = std::make_tuple(ENVMAP_FIELD(U64, "sequence", sequence));
};

template <>
struct Schema<GetResources> : EmptyBody {};

template <>
struct Schema<KeepMesh> : MeshIdBody {};

template <>
struct Schema<GetAtlas> : Plain {
  static constexpr auto fields =
      std::make_tuple(ENVMAP_FIELD(Enum, "format", format), ENVMAP_FIELD(Enum, "delivery", delivery),
                      ENVMAP_FIELD(U32, "level", level), ENVMAP_RESERVED("reserved"));
};

template <>
struct Schema<Subscribe> : Plain {
  static constexpr auto fields = std::make_tuple(ENVMAP_FIELD(U32, "events", events), ENVMAP_RESERVED("reserved"));
};

// ---- Replies --------------------------------------------------------------------------------------

template <>
struct Schema<Ack> : EmptyBody {};

template <>
struct Schema<MeshUploaded> : MeshIdBody {};

// Version 2 appends the environment generation (SPEC.md §5.7).
template <>
struct Schema<RenderedFrame> : OptionalStep<&RenderedFrame::environment_generation> {
  struct Derived {
    uint64_t byte_length = 0;
  };
  static Derived derive(const RenderedFrame& m) { return {m.image_size()}; }
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_FIELD(U32, "width", width), ENVMAP_FIELD(U32, "height", height), ENVMAP_FIELD(Enum, "mode", mode),
      ENVMAP_FIELD(Enum, "format", format), ENVMAP_FIELD(Enum, "delivery", delivery), ENVMAP_RESERVED("reserved"),
      ENVMAP_DERIVED(U64, "byte_length", byte_length), ENVMAP_FIELD(U64, "sequence", sequence),
      ENVMAP_FIELD(U64, "queue_ns", timing.queue_ns), ENVMAP_FIELD(U64, "uv_ns", timing.uv_ns),
      ENVMAP_FIELD(U64, "render_ns", timing.render_ns), ENVMAP_FIELD(U64, "readback_ns", timing.readback_ns),
      ENVMAP_FIELD(U64, "encode_ns", timing.encode_ns),
      ENVMAP_FIELD_SINCE(2, U64, "environment_generation", environment_generation.value()));
};

// Version 2 appends the environment generation (SPEC.md §5.9). The atlas size is redundant (a
// client need not know the layout rules): the encoder derives it, the decoder checks it.
template <>
struct Schema<UvBufferReply> : OptionalStep<&UvBufferReply::environment_generation> {
  struct Derived {
    uint32_t vertex_count = 0;
    uint32_t index_count = 0;
    uint32_t atlas_width = 0;
    uint32_t atlas_height = 0;
  };
  static Derived derive(const UvBufferReply& m) {
    const AtlasExtent extent = atlas_extent(m.atlas_layout, m.face_size, m.gutter);
    return {static_cast<uint32_t>(m.vertices.size()), static_cast<uint32_t>(m.indices.size()),
            static_cast<uint32_t>(extent.width), static_cast<uint32_t>(extent.height)};
  }
#define ENVMAP_FACE_RANGE(f)                                            \
  ENVMAP_FIELD(U32, "faces[" #f "].first_index", faces[f].first_index), \
      ENVMAP_FIELD(U32, "faces[" #f "].index_count", faces[f].index_count)
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_DERIVED(U32, "vertex_count", vertex_count), ENVMAP_DERIVED(U32, "index_count", index_count),
      ENVMAP_FIELD(Enum, "uv_kind", uv_kind), ENVMAP_FIELD(Enum, "atlas_layout", atlas_layout),
      ENVMAP_FIELD(U32, "face_size", face_size), ENVMAP_FIELD(U32, "gutter", gutter),
      ENVMAP_DERIVED(U32, "atlas_width", atlas_width), ENVMAP_DERIVED(U32, "atlas_height", atlas_height),
      ENVMAP_FACE_RANGE(0), ENVMAP_FACE_RANGE(1), ENVMAP_FACE_RANGE(2), ENVMAP_FACE_RANGE(3), ENVMAP_FACE_RANGE(4),
      ENVMAP_FACE_RANGE(5),  //
      ENVMAP_FIELD(U64, "triangles_in", counters.triangles_in), ENVMAP_FIELD(U64, "culled", counters.culled),
      ENVMAP_FIELD(U64, "clipped", counters.clipped), ENVMAP_FIELD(U64, "subdivided", counters.subdivided),
      ENVMAP_FIELD(U64, "triangles_out", counters.triangles_out),
      ENVMAP_FIELD(U64, "generate_ns", counters.generate_ns),
      ENVMAP_FIELD_SINCE(2, U64, "environment_generation", environment_generation.value()));
#undef ENVMAP_FACE_RANGE
};

template <>
struct Schema<Pong> : PayloadBody {};

template <>
struct Schema<ResourcesReply> : Plain {
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_FIELD(U64, "memory_budget", memory_budget), ENVMAP_FIELD(U64, "memory_used", memory_used),
      ENVMAP_FIELD(U64, "memory_peak", memory_peak), ENVMAP_FIELD(U64, "meshes_bytes", meshes_bytes),
      ENVMAP_FIELD(U64, "scene_bytes", scene_bytes), ENVMAP_FIELD(U64, "input_bytes", input_bytes),
      ENVMAP_FIELD(U64, "output_bytes", output_bytes), ENVMAP_FIELD(U64, "memfd_bytes", memfd_bytes),
      ENVMAP_FIELD(U64, "work_bytes", work_bytes), ENVMAP_FIELD(U64, "over_budget_refusals", over_budget_refusals),
      ENVMAP_FIELD(U64, "jobs_cancelled", jobs_cancelled), ENVMAP_FIELD(U32, "clients_connected", clients_connected),
      ENVMAP_FIELD(U32, "max_clients", max_clients), ENVMAP_FIELD(U32, "peer_connections", peer_connections),
      ENVMAP_FIELD(U32, "max_connections_per_peer", max_connections_per_peer),
      ENVMAP_FIELD(U32, "connection_meshes", connection_meshes),
      ENVMAP_FIELD(U32, "max_meshes_per_peer", max_meshes_per_peer),
      ENVMAP_FIELD(U32, "memfd_frames_in_flight", memfd_frames_in_flight),
      ENVMAP_FIELD(U32, "max_memfd_frames", max_memfd_frames), ENVMAP_FIELD(U32, "hello_timeout_ms", hello_timeout_ms),
      ENVMAP_FIELD(U32, "idle_timeout_ms", idle_timeout_ms));
};

// As uv_buffer's, the image size is redundant on the wire and checked by the decoder.
template <>
struct Schema<AtlasReply> : OneLayout {
  struct Derived {
    uint32_t width = 0;
    uint32_t height = 0;
    uint64_t byte_length = 0;
  };
  static Derived derive(const AtlasReply& m) {
    const AtlasExtent extent = m.extent();
    return {static_cast<uint32_t>(extent.width), static_cast<uint32_t>(extent.height), m.image_size()};
  }
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_DERIVED(U32, "width", width), ENVMAP_DERIVED(U32, "height", height),
      ENVMAP_FIELD(Enum, "atlas_layout", atlas_layout), ENVMAP_FIELD(U32, "face_size", face_size),
      ENVMAP_FIELD(U32, "gutter", gutter), ENVMAP_FIELD(Enum, "format", format),
      ENVMAP_FIELD(Enum, "delivery", delivery), ENVMAP_FIELD(U32, "level", level),
      ENVMAP_DERIVED(U64, "byte_length", byte_length),
      ENVMAP_FIELD(U64, "environment_generation", environment_generation), ENVMAP_FIELD(U64, "sequence", sequence),
      ENVMAP_FIELD(U64, "encode_ns", encode_ns));
};

template <>
struct Schema<Event> : Plain {
  static constexpr auto fields = std::make_tuple(ENVMAP_FIELD(Enum, "kind", kind), ENVMAP_FIELD(U32, "faces", faces),
                                                 ENVMAP_FIELD(U64, "generation", generation));
};

// The code and failed_type are u32 on the wire; the decoder checks them before they narrow.
template <>
struct Schema<ErrorReply> : OneLayout {
  struct Derived {
    uint32_t code = 0;
    uint32_t failed_type = 0;
    uint32_t message_length = 0;
  };
  static Derived derive(const ErrorReply& m) {
    return {static_cast<uint32_t>(m.code), m.failed_type, static_cast<uint32_t>(m.message.size())};
  }
  static constexpr auto fields = std::make_tuple(  //
      ENVMAP_DERIVED(U32, "code", code), ENVMAP_DERIVED(U32, "failed_type", failed_type),
      ENVMAP_DERIVED(U32, "message_length", message_length), ENVMAP_RESERVED("reserved"));
};

#undef ENVMAP_FIELD
#undef ENVMAP_FIELD_SINCE
#undef ENVMAP_RESERVED_SINCE
#undef ENVMAP_DERIVED
#undef ENVMAP_RESERVED

template <class M>
concept HasSchema = requires {
  Schema<M>::fields;
};

}  // namespace envmap::protocol::detail
