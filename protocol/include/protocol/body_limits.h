// The largest body each request type can have, known from the frame header alone (SPEC.md §3, §4).
//
// Only upload_mesh and upload_environment may carry large bodies; every other request has a fixed body,
// or (hello) one string past it. A receiver that knows the ceiling can refuse an oversized frame when
// its 24-byte header arrives, and skip the body instead of buffering up to max_frame_bytes of it:
//
//   reader.set_body_policy([&limits](const FrameHeader& h) { return check_request_body(h, limits); });
//
// The answer is the same code the decoder would give once the whole body were in (limit_exceeded for a
// body no valid message of its type can have, unknown_message_type, wrong_direction), only sooner.
#pragma once

#include <cstdint>
#include <optional>

#include "protocol/errors.h"
#include "protocol/frame.h"
#include "protocol/limits.h"

namespace envmap::protocol {

// The largest body a valid request of `type` can have under `limits`; nothing for an unknown type or a
// reply type. hello: 16 + max_string_bytes rounded up to 8; upload_mesh and upload_environment:
// max_frame_bytes - 24 (the framing limit is their only bound); every other request: its fixed size.
std::optional<uint64_t> max_request_body_bytes(uint16_t type, const Limits& limits);

// The daemon's side of a FrameReader::BodyPolicy: the error for a request header whose body need not
// be read (an unknown type, a reply type, a body longer than max_request_body_bytes), else nothing.
std::optional<MessageError> check_request_body(const FrameHeader& header, const Limits& limits);

}  // namespace envmap::protocol
