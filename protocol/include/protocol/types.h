// Small value types and enumerations of the wire format. Every enum's numeric value is its wire
// value (a u32 on the wire unless SPEC.md says otherwise), so never renumber one: append instead.
//
// The vector types are plain aggregates of float: the protocol depends on nothing (no GLM), and a
// daemon or client converts at its edge (they have the same layout as glm::vec2/vec3/mat4).
#pragma once

#include <array>
#include <cstdint>

#include "common/render_modes.h"

namespace envmap::protocol {

struct Vec2f {
  float x = 0.0f, y = 0.0f;
  friend bool operator==(const Vec2f&, const Vec2f&) = default;
};

struct Vec3f {
  float x = 0.0f, y = 0.0f, z = 0.0f;
  friend bool operator==(const Vec3f&, const Vec3f&) = default;
};

// A 4x4 matrix in column-major order (OpenGL and GLM order): element (row r, column c) is m[c * 4 + r],
// so m[12], m[13], m[14] hold the translation.
struct Mat4f {
  std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // identity
  friend bool operator==(const Mat4f&, const Mat4f&) = default;

  static Mat4f identity() { return {}; }
  static Mat4f translation(Vec3f t) {
    Mat4f r;
    r.m[12] = t.x;
    r.m[13] = t.y;
    r.m[14] = t.z;
    return r;
  }
};

// A handle to an uploaded mesh (sokol_gfx style): a slot index plus the generation of the slot when
// the mesh was created. When a mesh is released its slot's generation advances, so an old id names
// nothing and fails cleanly instead of silently naming the slot's next occupant. Generation 0 is never
// issued: a zeroed MeshId is "no mesh".
struct MeshId {
  uint32_t index = 0;
  uint32_t generation = 0;
  friend bool operator==(const MeshId&, const MeshId&) = default;
  bool is_null() const { return generation == 0; }
};

// The render modes, 0 to 5 in the order of common/render_modes.h (each mode's meaning is there).
enum class RenderMode : uint32_t {
#define ENVMAP_WIRE_RENDER_MODE(Enumerator, name) Enumerator,
  ENVMAP_RENDER_MODES(ENVMAP_WIRE_RENDER_MODE)
#undef ENVMAP_WIRE_RENDER_MODE
};
#define ENVMAP_WIRE_RENDER_MODE_ONE(Enumerator, name) +1
inline constexpr uint32_t kRenderModeCount = 0 ENVMAP_RENDER_MODES(ENVMAP_WIRE_RENDER_MODE_ONE);
#undef ENVMAP_WIRE_RENDER_MODE_ONE
static_assert(static_cast<uint32_t>(RenderMode::Atlas) == 0 && static_cast<uint32_t>(RenderMode::Raytrace) == 5 &&
                  kRenderModeCount == 6,
              "SPEC.md §4 numbers the modes atlas = 0 to raytrace = 5");

enum class ImageFormat : uint32_t {
  RawRgba8 = 0,     // 4 bytes per texel R, G, B, A; rows top to bottom, no row padding
  Png = 1,          // a complete PNG file
  RadianceHdr = 2,  // v2, upload_environment only: a complete Radiance RGBE (.hdr) file
  OpenExr = 3,      // v2, upload_environment only: a complete OpenEXR (.exr) file
};
// The formats of frames and atlases, and of a version 1 upload_environment.
inline constexpr uint32_t kImageFormatCount = 2;
// The formats of a version 2 upload_environment: also the HDR files, which the daemon tone-maps.
inline constexpr uint32_t kEnvironmentImageFormatCount = 4;
// The range of upload_environment's exposure (v2), in stops (the daemon's --env-exposure has the same).
inline constexpr float kMinExposureStops = -16.0f;
inline constexpr float kMaxExposureStops = 16.0f;

// How a Frame's image travels.
enum class Delivery : uint32_t {
  Inline = 0,  // in the frame body
  Memfd = 1,   // in a sealed memfd passed with SCM_RIGHTS (Unix sockets only; SPEC.md §6)
};
inline constexpr uint32_t kDeliveryCount = 2;

// The daemon's GL context backends (daemon/gl/context.h).
enum class Backend : uint32_t {
  EglDevice = 0,
  EglGbm = 1,
  EglSurfaceless = 2,
  OsMesa = 3,
};
inline constexpr uint32_t kBackendCount = 4;

// What the daemon's configuration asked for (hello_reply, version 2): one backend (the same numbers
// as Backend), the "auto" order, or no GL at all.
enum class BackendRequest : uint32_t {
  EglDevice = 0,
  EglGbm = 1,
  EglSurfaceless = 2,
  OsMesa = 3,
  Auto = 4,
  None = 5,
};
inline constexpr uint32_t kBackendRequestCount = 6;

// The built-in objects of select_scene, plus a mesh uploaded earlier.
enum class ObjectKind : uint32_t {
  UvSphere = 0,
  Icosphere = 1,
  Torus = 2,
  SmoothCube = 3,
  UploadedMesh = 4,
};
inline constexpr uint32_t kObjectKindCount = 5;

enum class RoomKind : uint32_t {
  None = 0,         // the environment is at infinity: only the uploaded environment is seen
  BuiltinRoom = 1,  // the paper's square room, a different texture on each wall, capture at its centre
};
inline constexpr uint32_t kRoomKindCount = 2;

// Which texture coordinates a UV buffer carries (the other ones are zero).
enum class UvKind : uint32_t {
  Affine = 0,      // uv only
  Projective = 1,  // uvq only
  Both = 2,
};
inline constexpr uint32_t kUvKindCount = 3;

// The arrangement of the six faces in one atlas (docs/DESIGN.md §2, geometry/atlas_layout.h).
enum class AtlasLayout : uint32_t {
  Grid3x2 = 0,          // +X -X +Y / -Y +Z -Z
  Strip6x1 = 1,         // +X -X +Y -Y +Z -Z
  HorizontalCross = 2,  // 4x3 cells: . +Y . . / -X +Z +X -Z / . -Y . .
};
inline constexpr uint32_t kAtlasLayoutCount = 3;

// What upload_environment carries: six separate faces, or one image in an atlas arrangement.
enum class EnvironmentLayout : uint32_t {
  SixFaces = 0,
  Grid3x2 = 1,
  Strip6x1 = 2,
  HorizontalCross = 3,
};
inline constexpr uint32_t kEnvironmentLayoutCount = 4;

// Version 3's render: how the environment textures are sampled. Trilinear needs the mip chains,
// which a daemon builds only when started with --mipmaps (config `[render] mipmaps`).
enum class TextureFilter : uint32_t {
  Default = 0,    // the daemon's setting (its --mipmaps): what version 1 and 2 renders get
  Bilinear = 1,   // one level, bilinear
  Trilinear = 2,  // mipmapped, linear between levels
};
inline constexpr uint32_t kTextureFilterCount = 3;

// Version 4's render and get_uvs: the quality preset the request's other fields start from
// (SPEC.md §5.6). Default is the daemon's setting (its --quality): what older requests get.
enum class QualityPreset : uint32_t {
  Default = 0,
  Fast = 1,       // one sample per pixel, no refinement, no box projection, bilinear
  Balanced = 2,   // 2x2 samples, refinement to 0.1 texel, box projection in a captured room
  Reference = 3,  // 4x4 samples, refinement to 0.05 texel, box projection in a captured room
};
inline constexpr uint32_t kQualityPresetCount = 4;

// Version 4's render and get_uvs: where the reflected environment is looked up from.
enum class Projection : uint32_t {
  Default = 0,   // the preset's rule: box projection when the environment was captured in the room
  Infinite = 1,  // the environment at infinity: directions alone, from the capture centre
  Box = 2,       // parallax-corrected against the room's box (a scene with a room only)
};
inline constexpr uint32_t kProjectionCount = 3;

}  // namespace envmap::protocol
