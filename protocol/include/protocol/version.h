// Protocol versions and their negotiation (SPEC.md §8).
//
// The protocol version governs the layout and meaning of message bodies; the header's framing
// version (frame.h) is separate and changes only with the header. hello's own layout and hello_reply's
// first field are frozen across all versions, so negotiation works whatever the peers speak.
#pragma once

#include <cstdint>
#include <optional>

namespace envmap::protocol {

// The versions this library speaks (SPEC.md §8). Version 2 is version 1 plus messages and error codes
// and a few longer layouts; version 3 is version 2 with render and get_uvs carrying the request's own
// quality; version 4 is version 3 with render and get_uvs naming a quality preset and a projection,
// and render its samples per pixel. The codec takes the connection's version for the layouts that differ; a daemon refuses
// the newer types on an older connection (unknown_message_type) and sends it only its error codes.
inline constexpr uint32_t kMinProtocolVersion = 1;
inline constexpr uint32_t kMaxProtocolVersion = 4;

struct VersionRange {
  uint32_t min = kMinProtocolVersion;
  uint32_t max = kMaxProtocolVersion;
};

// The highest version both ranges contain, or nothing when they do not overlap (or one is empty).
std::optional<uint32_t> negotiate_version(VersionRange client, VersionRange server = {});

}  // namespace envmap::protocol
