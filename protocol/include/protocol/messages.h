// One struct per message (SPEC.md §5). A value-initialised struct holds the documented defaults, so
// designated initialisers read well: Render{.eye = {0, 0, 3}, .width = 640, .height = 480}.
//
// The structs hold values, not wire bytes: counts and lengths are the sizes of the vectors and
// strings, and the encoder derives them. The decoder fills every field and has already validated
// each against the limits and the rules of SPEC.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "protocol/errors.h"
#include "protocol/frame.h"
#include "protocol/limits.h"
#include "protocol/types.h"
#include "protocol/version.h"

namespace envmap::protocol {

// The atlas texture's size in texels for a layout (docs/DESIGN.md §2: square cells of face_size + 2 gutter).
// 64-bit, so that hostile sizes cannot wrap.
struct AtlasExtent {
  uint64_t width = 0;
  uint64_t height = 0;
};
AtlasExtent atlas_extent(AtlasLayout layout, uint32_t face_size, uint32_t gutter);

// ---- Requests (client to daemon) ----------------------------------------------------------------

// The first request of every connection: the range of protocol versions the client speaks.
struct Hello {
  uint32_t min_version = kMinProtocolVersion;
  uint32_t max_version = kMaxProtocolVersion;
  std::string client_name{};  // for the daemon's logs; may be empty
  friend bool operator==(const Hello&, const Hello&) = default;
};

// Built-in objects and their parameters (daemon/geometry/mesh_builtin.h has their meshes).
struct UvSphereParams {
  uint32_t rings = 32;     // latitude bands, >= 2
  uint32_t segments = 64;  // longitude slices, >= 3
  float radius = 1.0f;     // > 0
  friend bool operator==(const UvSphereParams&, const UvSphereParams&) = default;
};
struct IcosphereParams {
  uint32_t level = 3;  // 0..10 subdivisions of the icosahedron
  float radius = 1.0f;
  friend bool operator==(const IcosphereParams&, const IcosphereParams&) = default;
};
struct TorusParams {
  float major_radius = 1.0f;     // > minor_radius
  float minor_radius = 0.25f;    // > 0
  uint32_t major_segments = 64;  // >= 3
  uint32_t minor_segments = 32;  // >= 3
  friend bool operator==(const TorusParams&, const TorusParams&) = default;
};
struct SmoothCubeParams {
  uint32_t subdivisions = 8;  // >= 1 quads along each face edge
  float half_size = 1.0f;     // > 0
  friend bool operator==(const SmoothCubeParams&, const SmoothCubeParams&) = default;
};
using SceneObject = std::variant<UvSphereParams, IcosphereParams, TorusParams, SmoothCubeParams, MeshId>;

struct SelectScene {
  SceneObject object = UvSphereParams{};
  Mat4f object_transform{};  // affine, invertible: model to world
  RoomKind room = RoomKind::BuiltinRoom;
  float room_half_size = 4.0f;  // metres (scene units) from the room's centre to a wall; 0 without a room
  friend bool operator==(const SelectScene&, const SelectScene&) = default;
};

struct UploadMesh {
  std::vector<Vec3f> positions{};   // object space
  std::vector<Vec3f> normals{};     // one per position, not zero (the daemon normalises)
  std::vector<uint32_t> indices{};  // counter-clockwise triangles, each < positions.size()
  friend bool operator==(const UploadMesh&, const UploadMesh&) = default;
};

struct ReleaseMesh {
  MeshId mesh{};
  friend bool operator==(const ReleaseMesh&, const ReleaseMesh&) = default;
};

struct EnvironmentImage {
  ImageFormat format = ImageFormat::RawRgba8;
  uint32_t width = 0;  // texels; for PNG, equal to the PNG's own IHDR width
  uint32_t height = 0;
  std::vector<uint8_t> data{};  // RawRgba8: width * height * 4 bytes; otherwise the file
  friend bool operator==(const EnvironmentImage&, const EnvironmentImage&) = default;
};
// (For RadianceHdr and OpenExr, width and height must equal the file's own; the daemon checks them
// against the file's header before it decodes a pixel.)

struct UploadEnvironment {
  EnvironmentLayout layout = EnvironmentLayout::SixFaces;
  // SixFaces: six square images of one size, in face order +X -X +Y -Y +Z -Z.
  // Otherwise one image holding the faces edge to edge without gutters in that arrangement.
  std::vector<EnvironmentImage> images{};
  // The version 2 layout's exposure in stops, [kMinExposureStops, kMaxExposureStops], added to the
  // daemon's own for the HDR images (the 8-bit ones are not tone-mapped). Set: the version 2 layout
  // is encoded (a version 2 connection needs it, and decodes it always); unset: the version 1 layout,
  // which cannot carry HDR images.
  std::optional<float> exposure_stops{};
  friend bool operator==(const UploadEnvironment&, const UploadEnvironment&) = default;
};

// Version 3: the quality a render or get_uvs asks for itself (SPEC.md §5.6, §5.8). Version 1 and 2
// requests cannot say; they get the daemon's settings (--max-direction-error, --mipmaps) and the
// kiosk's pose substitution, which is what these fields default to.
inline constexpr uint32_t kQualityExactPose = 1u << 0;          // render only: never the kiosk's preset
inline constexpr uint32_t kQualityDirectionErrorSet = 1u << 1;  // max_direction_error replaces the daemon's
inline constexpr uint32_t kRenderQualityFlags = kQualityExactPose | kQualityDirectionErrorSet;
inline constexpr uint32_t kUvQualityFlags = kQualityDirectionErrorSet;
inline constexpr float kMaxDirectionErrorTexels = 1000.0f;  // as envmap-render's --max-direction-error
inline constexpr uint32_t kMaxReferenceSamples = 8;         // raytrace: up to 8x8 rays per pixel

struct RenderQuality {
  uint32_t flags = 0;                // kQuality* bits of kRenderQualityFlags
  float max_direction_error = 0.0f;  // texels of the atlas face, 0 = off; must be 0 without kQualityDirectionErrorSet
  TextureFilter texture_filter = TextureFilter::Default;
  uint32_t reference_samples = 0;  // raytrace: N x N rays per pixel, 0 and 1 = one ray
  friend bool operator==(const RenderQuality&, const RenderQuality&) = default;
};

struct UvQuality {
  uint32_t flags = 0;                // kQuality* bits of kUvQualityFlags
  float max_direction_error = 0.0f;  // as RenderQuality's
  friend bool operator==(const UvQuality&, const UvQuality&) = default;
};

// Version 4: the preset a render or get_uvs starts from, its projection and (render) its samples
// per pixel (SPEC.md §5.6, §5.8). The version 3 fields still override the preset where they say so
// (a direction_error_set bound, a texture filter other than default).
inline constexpr uint32_t kMaxSamplesPerAxis = 4;  // GL modes: up to 4x4 samples per pixel

struct RenderPresetQuality {
  QualityPreset preset = QualityPreset::Default;
  Projection projection = Projection::Default;
  uint32_t samples_per_axis = 0;  // GL modes: N x N samples per pixel; 0 = the preset's
  friend bool operator==(const RenderPresetQuality&, const RenderPresetQuality&) = default;
};

struct UvPresetQuality {
  QualityPreset preset = QualityPreset::Default;
  Projection projection = Projection::Default;
  friend bool operator==(const UvPresetQuality&, const UvPresetQuality&) = default;
};

struct Render {
  Vec3f eye{0.0f, 0.0f, 3.0f};  // world space
  Vec3f target{0.0f, 0.0f, 0.0f};
  Vec3f up{0.0f, 1.0f, 0.0f};      // not parallel to target - eye
  float vertical_fov_deg = 45.0f;  // (0, 180)
  uint32_t width = 640;            // pixels, 1..max_image_dimension
  uint32_t height = 480;
  RenderMode mode = RenderMode::AtlasProj;
  bool box_projection = false;
  ImageFormat format = ImageFormat::RawRgba8;
  Delivery delivery = Delivery::Inline;
  // Set: the version 3 layout is encoded (a version 3 connection needs it, and decodes it always);
  // unset: the version 1 and 2 layout.
  std::optional<RenderQuality> quality{};
  // Set with quality: the version 4 layout (a version 4 connection needs both, and decodes them always).
  std::optional<RenderPresetQuality> preset_quality{};
  friend bool operator==(const Render&, const Render&) = default;
};

// The widest gutter an atlas may have (geometry's AtlasLayout::kMaxGutter).
inline constexpr uint32_t kMaxAtlasGutter = 64;

struct GetUvs {
  Vec3f eye{0.0f, 0.0f, 3.0f};
  bool cull_backfaces = true;
  Mat4f object_transform{};  // affine, invertible; replaces the scene's for this buffer only
  UvKind uv_kind = UvKind::Both;
  AtlasLayout atlas_layout = AtlasLayout::Grid3x2;
  uint32_t face_size = 512;                         // texels, 1..max_image_dimension
  uint32_t gutter = 2;                              // texels, 1..min(64, face_size)
  std::optional<UvQuality> quality{};               // set: the version 3 layout, as Render's
  std::optional<UvPresetQuality> preset_quality{};  // set with quality: the version 4 layout, as Render's
  friend bool operator==(const GetUvs&, const GetUvs&) = default;
};

struct GetStats {
  friend bool operator==(const GetStats&, const GetStats&) = default;
};

struct Ping {
  uint64_t payload = 0;  // echoed by pong (a client's timestamp, say)
  friend bool operator==(const Ping&, const Ping&) = default;
};

// Version 2 (SPEC.md §6): the client is done with the memfd frame of this sequence (it has unmapped and
// closed it), so the daemon stops counting it among the connection's frames in flight.
struct ReleaseFrame {
  uint64_t sequence = 0;  // as the frame message carried it; not 0
  friend bool operator==(const ReleaseFrame&, const ReleaseFrame&) = default;
};

// Version 2: asks for the daemon's resource model at a glance (answered by ResourcesReply).
struct GetResources {
  friend bool operator==(const GetResources&, const GetResources&) = default;
};

// Version 2: asks that a mesh this connection uploaded outlive the connection. The daemon allows it
// only for peers its configuration lists, and refuses it (not_owner) for another connection's mesh.
struct KeepMesh {
  MeshId mesh{};
  friend bool operator==(const KeepMesh&, const KeepMesh&) = default;
};

// Version 2: asks for the daemon's current atlas texture (answered by AtlasReply), the faces and the
// gutters it draws from, so that a thin client can draw uv_buffers with plain 2D texturing.
// `level` picks a mip level of it (SPEC.md §5.17): level k is the atlas of the faces box-filtered k
// times, with faces of face_size / 2^k and gutters of gutter / 2^k texels, each gutter refilled from
// the neighbours at that level: what the daemon's mipmapped atlas texture holds there
// (gl/atlas_image.h). Only levels whose face size and gutter halve exactly and whose gutter keeps at
// least one texel exist (atlas_level_count); the gutter is at most 64, so no atlas has a level past 6.
inline constexpr uint32_t kMaxAtlasLevel = 6;
struct GetAtlas {
  ImageFormat format = ImageFormat::Png;
  Delivery delivery = Delivery::Inline;
  uint32_t level = 0;  // 0..kMaxAtlasLevel; the daemon refuses one its atlas does not have (limit_exceeded)
  friend bool operator==(const GetAtlas&, const GetAtlas&) = default;
};
// How many exact levels an atlas of level-0 face size and gutter has (>= 1 for a valid atlas): level k
// exists when 2^k divides both and gutter / 2^k >= 1. The rule the daemon's mip chain is built by.
uint32_t atlas_level_count(uint32_t face_size, uint32_t gutter);

// The events a connection may subscribe to (SPEC.md §5.18); each kind's bit in Subscribe::events is
// 1 << kind.
enum class EventKind : uint32_t {
  EnvironmentChanged = 0,  // the environment's generation advanced (an upload, the camera, SIGHUP)
  SceneChanged = 1,        // the mirror, its transform or the room changed (select_scene, SIGHUP)
  ShuttingDown = 2,        // the daemon is stopping (SIGTERM)
};
inline constexpr uint32_t kEventKindCount = 3;
inline constexpr uint32_t event_bit(EventKind kind) { return 1u << static_cast<uint32_t>(kind); }
inline constexpr uint32_t kAllEvents = (1u << kEventKindCount) - 1;

// Version 2: the events this connection wants pushed from now on (replacing any earlier mask; 0
// unsubscribes). Answered by ack.
struct Subscribe {
  uint32_t events = 0;  // EventKind bits; no other bit
  friend bool operator==(const Subscribe&, const Subscribe&) = default;
};

// ---- Replies (daemon to client) -----------------------------------------------------------------

// The answer to select_scene, upload_environment, release_mesh, release_frame and keep_mesh: done.
struct Ack {
  friend bool operator==(const Ack&, const Ack&) = default;
};

struct Capabilities {
  std::vector<RenderMode> modes{};
  std::vector<ImageFormat> formats{};
  std::vector<Delivery> deliveries{};  // Memfd only on a connection that can pass fds
  std::vector<Backend> backends{};     // built into this daemon
  Backend active_backend = Backend::EglSurfaceless;
  // Version 2 only (a version 1 hello_reply has neither; they stay Auto and empty): what the
  // configuration asked for, and why active_backend is another one. Empty: no fallback.
  BackendRequest requested_backend = BackendRequest::Auto;
  std::string backend_fallback_reason{};  // "egl-gbm: /dev/dri/renderD128: ...; ..."
  friend bool operator==(const Capabilities&, const Capabilities&) = default;
};

struct HelloReply {
  uint32_t version = kMaxProtocolVersion;  // chosen: every later message uses its layouts
  Capabilities capabilities{};
  Limits limits{};                   // the daemon's effective limits
  std::string server_description{};  // "envmapd 0.1.0, egl-surfaceless: OpenGL ES 3.2 Mesa ..."
  friend bool operator==(const HelloReply&, const HelloReply&) = default;
};

struct MeshUploaded {
  MeshId mesh{};
  friend bool operator==(const MeshUploaded&, const MeshUploaded&) = default;
};

// Nanoseconds spent on a render, as the daemon measured them (0 where a stage did not run).
struct FrameTiming {
  uint64_t queue_ns = 0;     // request received to render started
  uint64_t uv_ns = 0;        // CPU texture coordinates (a cache hit costs 0)
  uint64_t render_ns = 0;    // GL draw to finish
  uint64_t readback_ns = 0;  // glReadPixels
  uint64_t encode_ns = 0;    // PNG compression
  friend bool operator==(const FrameTiming&, const FrameTiming&) = default;
};

// The reply to render (wire name "frame"). Its body is kFrameFixedBodySize bytes of fields (version 1;
// kFrameFixedBodySizeV2 on version 2, which appends the environment generation), then the inline
// image (padded to 8) when delivery is inline.
inline constexpr uint32_t kFrameFixedBodySize = 80;
inline constexpr uint32_t kFrameFixedBodySizeV2 = 88;
struct RenderedFrame {
  uint32_t width = 0;
  uint32_t height = 0;
  RenderMode mode = RenderMode::AtlasProj;
  ImageFormat format = ImageFormat::RawRgba8;
  Delivery delivery = Delivery::Inline;
  uint64_t sequence = 0;  // the daemon's count of frames rendered so far, this one included
  FrameTiming timing{};
  // Inline: the image bytes. Memfd: empty, the image is in the fd that comes with the frame.
  std::vector<uint8_t> inline_data{};
  // Memfd: the image's length in bytes in the fd. Inline: 0 (inline_data.size() is the length).
  uint64_t memfd_size = 0;
  // Version 2 only: the environment generation the frame was rendered from. The encoder writes the
  // version 2 layout exactly when it is set; the decoder sets it exactly when decoding version 2.
  std::optional<uint64_t> environment_generation{};

  uint64_t image_size() const { return delivery == Delivery::Inline ? inline_data.size() : memfd_size; }
  friend bool operator==(const RenderedFrame&, const RenderedFrame&) = default;
};

// One vertex of a UV buffer, 48 bytes, the layout of geometry's UvVertex and of one GL vertex buffer.
struct UvVertex {
  Vec3f position{};   // world space
  Vec3f normal{};     // world space, unit length
  Vec2f uv{};         // affine atlas coordinates
  Vec3f uvq{};        // projective (u q, v q, q)
  uint32_t face = 0;  // cube face 0..5: +X -X +Y -Y +Z -Z
  friend bool operator==(const UvVertex&, const UvVertex&) = default;
};
static_assert(sizeof(UvVertex) == 48, "UvVertex is a wire layout");

struct FaceRange {
  uint32_t first_index = 0;  // into UvBufferReply::indices
  uint32_t index_count = 0;  // a multiple of 3
  friend bool operator==(const FaceRange&, const FaceRange&) = default;
};

// What the UV generator did for this buffer.
struct UvCounters {
  uint64_t triangles_in = 0;
  uint64_t culled = 0;
  uint64_t clipped = 0;
  uint64_t subdivided = 0;
  uint64_t triangles_out = 0;
  uint64_t generate_ns = 0;  // 0 when the buffer came from the cache
  friend bool operator==(const UvCounters&, const UvCounters&) = default;
};

// The reply to get_uvs (wire name "uv_buffer"): the mesh clipped against the cube faces.
struct UvBufferReply {
  UvKind uv_kind = UvKind::Both;
  AtlasLayout atlas_layout = AtlasLayout::Grid3x2;
  uint32_t face_size = 512;
  uint32_t gutter = 2;
  std::vector<UvVertex> vertices{};
  std::vector<uint32_t> indices{};   // triangles grouped by face, in face order
  std::array<FaceRange, 6> faces{};  // each face's slice of indices, contiguous and in order
  UvCounters counters{};
  // Version 2 only, as RenderedFrame's: the environment generation when the buffer was made, so a
  // client refetches the atlas (get_atlas) only when it changed. Fixed body 128 bytes, 136 on v2.
  std::optional<uint64_t> environment_generation{};
  friend bool operator==(const UvBufferReply&, const UvBufferReply&) = default;
};

// The reply to get_stats (wire name "stats"): the daemon's counters since it started.
// A counter of version 3's stats beyond the thirteen named fields (SPEC.md §5.10): its name is 1 to
// 31 bytes of [a-z0-9_], starting with a letter, and no counter's name appears twice.
inline constexpr size_t kStatsNameBytes = 32;  // on the wire: the name, NUL-padded
inline constexpr uint32_t kMaxStatsCounters = 256;
struct StatsCounter {
  std::string name;
  uint64_t value = 0;
  friend bool operator==(const StatsCounter&, const StatsCounter&) = default;
};

struct StatsReply {
  uint64_t uptime_ns = 0;
  uint64_t clients_connected = 0;  // now
  uint64_t clients_total = 0;      // ever accepted
  uint64_t requests_total = 0;
  uint64_t message_errors = 0;  // error replies that left the connection open
  uint64_t framing_errors = 0;  // connections closed for broken framing
  uint64_t frames_rendered = 0;
  uint64_t frames_superseded = 0;  // renders dropped for a newer one
  uint64_t uv_buffers_generated = 0;
  uint64_t uv_cache_hits = 0;
  uint64_t meshes_live = 0;
  uint64_t bytes_received = 0;
  uint64_t bytes_sent = 0;
  // True: the version 3 layout, a list of named counters (the fields above by their names, then
  // `more`), so that a daemon adds counters without a new version and a client shows what it does
  // not know. False: the version 1 and 2 layout, the thirteen fields alone (`more` must be empty).
  bool counter_list = false;
  std::vector<StatsCounter> more{};
  friend bool operator==(const StatsReply&, const StatsReply&) = default;
};

// The thirteen named counters, in the version 1 layout's order, as SPEC.md §5.10 names them.
struct StatsField {
  std::string_view name;
  uint64_t StatsReply::*member;
};
inline constexpr std::array<StatsField, 13> kStatsFields = {{
    {"uptime_ns", &StatsReply::uptime_ns},
    {"clients_connected", &StatsReply::clients_connected},
    {"clients_total", &StatsReply::clients_total},
    {"requests_total", &StatsReply::requests_total},
    {"message_errors", &StatsReply::message_errors},
    {"framing_errors", &StatsReply::framing_errors},
    {"frames_rendered", &StatsReply::frames_rendered},
    {"frames_superseded", &StatsReply::frames_superseded},
    {"uv_buffers_generated", &StatsReply::uv_buffers_generated},
    {"uv_cache_hits", &StatsReply::uv_cache_hits},
    {"meshes_live", &StatsReply::meshes_live},
    {"bytes_received", &StatsReply::bytes_received},
    {"bytes_sent", &StatsReply::bytes_sent},
}};

struct Pong {
  uint64_t payload = 0;  // the ping's
  friend bool operator==(const Pong&, const Pong&) = default;
};

// The reply to get_resources (wire name "resources", version 2): the daemon's memory budget and what
// holds it, and the bounds on connections, meshes and memfd frames, with where the asking connection
// stands against each (SPEC.md §5.16, §10). A fixed body of kResourcesBodySize bytes: the u64 fields
// in this order, then the u32 fields.
inline constexpr uint32_t kResourcesBodySize = 128;
struct ResourcesReply {
  uint64_t memory_budget = 0;  // bytes
  uint64_t memory_used = 0;    // bytes counted against the budget now
  uint64_t memory_peak = 0;    // the most memory_used has been
  uint64_t meshes_bytes = 0;   // parts of memory_used, by what holds them (SPEC.md §10)
  uint64_t scene_bytes = 0;
  uint64_t input_bytes = 0;
  uint64_t output_bytes = 0;
  uint64_t memfd_bytes = 0;
  uint64_t work_bytes = 0;
  uint64_t over_budget_refusals = 0;  // requests refused with over_budget (or busy on v1)
  uint64_t jobs_cancelled = 0;
  uint32_t clients_connected = 0;
  uint32_t max_clients = 0;
  uint32_t peer_connections = 0;  // the asking peer's connections
  uint32_t max_connections_per_peer = 0;
  uint32_t connection_meshes = 0;  // meshes the asking connection owns
  uint32_t max_meshes_per_peer = 0;
  uint32_t memfd_frames_in_flight = 0;  // the asking connection's (SPEC.md §6)
  uint32_t max_memfd_frames = 0;
  uint32_t hello_timeout_ms = 0;
  uint32_t idle_timeout_ms = 0;  // 0: connections never time out for idleness
  friend bool operator==(const ResourcesReply&, const ResourcesReply&) = default;
};

// The reply to get_atlas (wire name "atlas", version 2): the atlas texture the daemon draws atlas
// modes with, texel for texel (faces plus neighbour-filled gutters, docs/DESIGN.md §2), and what it was
// made from. A fixed body of kAtlasFixedBodySize bytes, then the inline image (padded to 8).
inline constexpr uint32_t kAtlasFixedBodySize = 64;
struct AtlasReply {
  AtlasLayout atlas_layout = AtlasLayout::Grid3x2;
  uint32_t face_size = 0;  // texels, of level 0 (what get_uvs names; the level's faces are face_size >> level)
  uint32_t gutter = 0;     // texels, of level 0, 1..min(64, face_size)
  uint32_t level = 0;      // the mip level the image is, < atlas_level_count(face_size, gutter)
  ImageFormat format = ImageFormat::Png;
  Delivery delivery = Delivery::Inline;
  uint64_t environment_generation = 0;
  // Memfd: what release_frame names it by (2^63 + a count of atlas memfds, never a frame's). Inline: 0.
  uint64_t sequence = 0;
  uint64_t encode_ns = 0;              // building the atlas and encoding it
  std::vector<uint8_t> inline_data{};  // Inline: the image; Memfd: empty
  uint64_t memfd_size = 0;             // Memfd: the image's length in the fd; Inline: 0

  // The image's width and height in texels: the level's, from the layout, face size and gutter halved
  // `level` times (the wire carries both).
  AtlasExtent extent() const;
  uint64_t image_size() const { return delivery == Delivery::Inline ? inline_data.size() : memfd_size; }
  friend bool operator==(const AtlasReply&, const AtlasReply&) = default;
};
inline constexpr uint64_t kAtlasSequenceBase = uint64_t{1} << 63;

// A pushed event (wire name "event", version 2): request id 0, answers no request, sent only for the
// kinds the connection subscribed to. The daemon coalesces what a slow reader has not taken yet
// (SPEC.md §5.19): a client may miss intermediate generations, never the newest.
struct Event {
  EventKind kind = EventKind::EnvironmentChanged;
  // EnvironmentChanged: the faces that changed since the last event sent (bit f = face f, +X -X +Y -Y
  // +Z -Z), not 0. Other kinds: 0.
  uint32_t faces = 0;
  // EnvironmentChanged: the new environment generation; SceneChanged: the new scene generation;
  // ShuttingDown: 0.
  uint64_t generation = 0;
  friend bool operator==(const Event&, const Event&) = default;
};
inline constexpr uint32_t kAllFaces = 0x3F;

// The reply to a request that failed. Its header carries the failed request's id (0 for a framing
// error, which may not have a readable id).
struct ErrorReply {
  ErrorCode code = ErrorCode::Internal;
  uint16_t failed_type = 0;  // the type of the failed request as it was sent, 0 if unknown
  std::string message{};     // one line for humans; clients branch on code, never on this
  friend bool operator==(const ErrorReply&, const ErrorReply&) = default;
};

// In wire type order (message_table.h). The codec decodes the version 2 types on any connection (the
// daemon refuses them on a version 1 one); only frame and uv_buffer differ between the versions (the
// environment generation), so only their decoding takes the connection's version.
namespace detail {
// std::variant of the types after the first: the table's expansion starts each entry with a comma,
// so the list opens with a placeholder.
template <class First, class... Rest>
struct VariantOfRest {
  using type = std::variant<Rest...>;
};
}  // namespace detail
#define ENVMAP_MESSAGE_STRUCT(Enumerator, value, wire, Struct, since) , Struct
using Request = detail::VariantOfRest<void ENVMAP_PROTOCOL_REQUESTS(ENVMAP_MESSAGE_STRUCT)>::type;
using Reply = detail::VariantOfRest<void ENVMAP_PROTOCOL_REPLIES(ENVMAP_MESSAGE_STRUCT)>::type;
using Message = detail::VariantOfRest<void ENVMAP_PROTOCOL_MESSAGES(ENVMAP_MESSAGE_STRUCT)>::type;
#undef ENVMAP_MESSAGE_STRUCT

// The wire type of each message struct: message_type_of<Render>() == MessageType::Render. Not a
// message struct: a compile error.
namespace detail {
template <class T>
struct MessageTypeOf;
#define ENVMAP_MESSAGE_TYPE_OF(Enumerator, value, wire, Struct, since) \
  template <>                                                          \
  struct MessageTypeOf<Struct> {                                       \
    static constexpr MessageType type = MessageType::Enumerator;       \
  };
ENVMAP_PROTOCOL_MESSAGES(ENVMAP_MESSAGE_TYPE_OF)
#undef ENVMAP_MESSAGE_TYPE_OF
}  // namespace detail

template <class T>
constexpr MessageType message_type_of() {
  return detail::MessageTypeOf<T>::type;
}

// Names used in SPEC.md and error details.
std::string_view render_mode_name(RenderMode mode);             // "atlas", "atlas-proj", "cubemap-vertex", ...
std::string_view image_format_name(ImageFormat format);         // "raw-rgba8", "png"
std::string_view backend_name(Backend backend);                 // "egl-device", "egl-gbm", "egl-surfaceless", "osmesa"
std::string_view backend_request_name(BackendRequest request);  // backend_name's, "auto", "none"
std::string_view atlas_layout_name(AtlasLayout layout);         // "3x2", "6x1", "cross"
std::string_view texture_filter_name(TextureFilter filter);     // "default", "bilinear", "trilinear"
std::string_view quality_preset_name(QualityPreset preset);     // "default", "fast", "balanced", "reference"
std::string_view projection_name(Projection projection);        // "default", "infinite", "box"

}  // namespace envmap::protocol
