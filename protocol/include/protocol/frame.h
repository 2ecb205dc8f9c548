// The frame: a fixed 24-byte header, then a body whose length is a multiple of 8 (SPEC.md §3).
//
//   offset  size  field
//        0     4  magic        "EMAP" (45 4D 41 50)
//        4     2  version      u16, framing version, 1
//        6     2  type         u16, MessageType
//        8     4  flags        u32, bit 0 = an fd accompanies this frame (kFlagFdAttached)
//       12     4  body_length  u32, bytes after the header, a multiple of 8
//       16     8  request_id   u64, chosen by the client, echoed by the reply
//
// The header is 8-aligned in length, so every body and every 8-byte field at an 8-aligned body offset
// is 8-aligned in a stream buffer that starts aligned (libwayland keeps 4-byte words aligned alike).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "protocol/message_table.h"

namespace envmap::protocol {

inline constexpr std::array<uint8_t, 4> kMagic = {'E', 'M', 'A', 'P'};
// The framing version: the layout of the header. It changes only if the header does; message
// layouts are versioned separately by hello's negotiation (version.h).
inline constexpr uint16_t kFrameVersion = 1;
inline constexpr uint32_t kHeaderSize = 24;
inline constexpr uint32_t kBodyAlignment = 8;

// Flags of the header. Every other bit is reserved and must be zero.
inline constexpr uint32_t kFlagFdAttached = 1u << 0;
inline constexpr uint32_t kKnownFlags = kFlagFdAttached;

// Requests (client to daemon) have bit 15 clear; replies (daemon to client) have it set
// (message_table.h lists them all, with the version that added each: SPEC.md §8).
enum class MessageType : uint16_t {
#define ENVMAP_MESSAGE_ENUMERATOR(Enumerator, value, wire, Struct, since) Enumerator = value,
  ENVMAP_PROTOCOL_MESSAGES(ENVMAP_MESSAGE_ENUMERATOR)
#undef ENVMAP_MESSAGE_ENUMERATOR
};

inline constexpr uint16_t kReplyBit = 0x8000;

bool is_known_message_type(uint16_t value);
inline bool is_request_type(uint16_t value) { return (value & kReplyBit) == 0; }
// "hello", "select_scene", ..., "error"; "unknown" for a value this library does not know.
std::string_view message_type_name(MessageType type);
// The protocol version that added the type (1 or 2); 0 for a value this library does not know. A
// connection that negotiated an older version does not have the type.
uint32_t message_first_version(MessageType type);

struct FrameHeader {
  uint16_t version = kFrameVersion;
  uint16_t type = 0;  // raw: a MessageType when is_known_message_type(type)
  uint32_t flags = 0;
  uint32_t body_length = 0;
  uint64_t request_id = 0;

  bool fd_attached() const { return (flags & kFlagFdAttached) != 0; }
  MessageType message_type() const { return static_cast<MessageType>(type); }
};

// A whole frame as the reader yields it; the body is exactly header.body_length bytes.
struct Frame {
  FrameHeader header;
  std::vector<uint8_t> body;
};

// Appends the 24 header bytes to `out`.
void append_header(const FrameHeader& header, std::vector<uint8_t>& out);
// Reads the 24 header bytes at the start of `bytes` (no checks beyond the size; FrameReader checks).
std::optional<FrameHeader> read_header(std::span<const uint8_t> bytes);

}  // namespace envmap::protocol
