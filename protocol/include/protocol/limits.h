// The limits every decoder checks before it trusts a length or a count (SPEC.md §4).
//
// The defaults are the protocol's ceilings: configuration may lower any of them (Limits::lowered_to)
// but never raise one, so both peers can rely on the defaults as the largest thing anyone will send.
// The daemon announces its effective limits in hello_reply; a client should stay within them.
//
// Every default is small enough that products of two of them fit comfortably in 64 bits, and the
// frame ceiling keeps any single allocation a decoder makes below 1 GiB.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace envmap::protocol {

struct Limits {
  // Header plus body, in bytes. A frame larger than this is a framing error (the stream is closed).
  uint32_t max_frame_bytes = 512u << 20;  // 512 MiB: six 4096^2 RGBA8 faces fit
  // Length of any string (client name, error message), in bytes of UTF-8.
  uint32_t max_string_bytes = 4096;
  // Width or height of any image: uploaded faces/atlases, render sizes, frames, atlas face sizes.
  uint32_t max_image_dimension = 8192;
  uint32_t max_mesh_vertices = 1u << 23;  // upload_mesh: 8 388 608 vertices
  uint32_t max_mesh_indices = 3u << 24;   // upload_mesh: 50 331 648 indices (16M triangles)
  // Triangles of a built-in object (select_scene), computed from its parameters before it is built.
  uint32_t max_scene_triangles = 1u << 25;
  uint32_t max_uv_vertices = 1u << 23;  // uv_buffer replies (48 bytes each)
  uint32_t max_uv_indices = 3u << 24;   // uv_buffer replies

  friend bool operator==(const Limits&, const Limits&) = default;

  // The ceilings (the defaults).
  static Limits protocol_maximum() { return Limits{}; }

  // Each field the smaller of this and `other`: apply a configuration, or a peer's announced limits.
  Limits lowered_to(const Limits& other) const;

  // Empty when every field is within [floor, ceiling]; else a sentence naming the first bad field.
  // The floors keep the protocol usable (a frame must hold a hello_reply and an error message).
  std::optional<std::string> check() const;
};

// Floors for Limits::check.
inline constexpr uint32_t kMinFrameBytesLimit = 4096;
inline constexpr uint32_t kMinStringBytesLimit = 64;

}  // namespace envmap::protocol
