// Protocol versions and their negotiation (SPEC.md §8).
//
// The protocol version governs the layout and meaning of message bodies; the header's framing
// version (frame.h) is separate and changes only with the header. hello's own layout and hello_reply's
// first field are frozen across all versions, so negotiation works whatever the peers speak.
#pragma once

#include <cstdint>
#include <optional>

namespace envmap::protocol {

// The versions this library speaks. Version 2 is version 1 plus messages and error codes (SPEC.md §8);
// no v1 layout changed, so the codec itself needs no version: a daemon refuses the v2-only types on a
// v1 connection (unknown_message_type) and sends v1 connections only v1 error codes.
inline constexpr uint32_t kMinProtocolVersion = 1;
inline constexpr uint32_t kMaxProtocolVersion = 2;

struct VersionRange {
  uint32_t min = kMinProtocolVersion;
  uint32_t max = kMaxProtocolVersion;
};

// The highest version both ranges contain, or nothing when they do not overlap (or one is empty).
std::optional<uint32_t> negotiate_version(VersionRange client, VersionRange server = {});

}  // namespace envmap::protocol
