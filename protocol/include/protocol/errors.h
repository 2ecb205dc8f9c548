// Error codes of the error message, and the two kinds of failure a decoder reports (SPEC.md §7).
//
//  * A FramingError means the byte stream can no longer be split into frames safely: the receiver
//    sends an error (request id 0) and closes the connection.
//  * A MessageError means one well-framed message was bad: the frame has already been consumed, the
//    receiver answers with an error carrying the request's id, and the connection stays usable.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "common/expected.h"

namespace envmap::protocol {

enum class ErrorCode : uint32_t {
  // 1..15: framing errors. The connection is closed after the error is sent.
  BadMagic = 1,                 // the first four bytes of a header are not "EMAP"
  UnsupportedFrameVersion = 2,  // the header's framing version is not 1
  FrameTooLarge = 3,            // header + body_length exceeds max_frame_bytes
  MisalignedBodyLength = 4,     // body_length is not a multiple of 8

  // 16..31: message errors found by the decoder. The connection stays usable.
  UnknownMessageType = 16,
  WrongDirection = 17,    // a reply type sent to the daemon, or a request type to a client
  TruncatedBody = 18,     // the body ends before the fields and arrays its counts announce
  TrailingBytes = 19,     // the body continues past them
  InvalidFlags = 20,      // a reserved flag bit, or the fd flag where the message has no fd
  InvalidField = 21,      // a bad enum value, reserved field or padding not zero, bad geometry...
  NonFiniteFloat = 22,    // NaN or infinity in a float field
  LimitExceeded = 23,     // a length or count above a limit
  InvalidRequestId = 24,  // request id 0 on a request

  // 32..63: the request was well formed but the daemon cannot do it. The connection stays usable,
  // except after UnsupportedVersion (no common version) and TimedOut: the daemon then closes.
  UnsupportedVersion = 32,  // hello: no version in common
  HelloRequired = 33,       // a request before hello
  HelloRepeated = 34,       // a second hello on the connection
  UnknownMeshId = 35,       // the mesh id's index names no slot
  StaleMeshId = 36,         // the slot exists but the id's generation is old (mesh released)
  UnsupportedMode = 37,     // a mode this daemon does not offer, or box projection where it cannot
  UnsupportedFormat = 38,
  UnsupportedDelivery = 39,  // memfd on a connection that cannot pass file descriptors (TCP)
  ImageDecodeFailed = 40,    // a PNG that does not decode
  NotReady = 41,             // the request needs something not set up yet (a scene, an environment)
  Busy = 42,                 // the connection's request queue is full; retry later
  Superseded = 43,           // a render dropped because a newer render on the connection replaced it
  ShuttingDown = 44,
  // 45..47 exist from version 2 on (SPEC.md §8); a v1 connection gets the older code in brackets.
  OverBudget = 45,  // the memory budget (or this peer's share of it) cannot take it now [busy]
  NotOwner = 46,    // the mesh is another connection's, or this peer may not keep meshes [unknown_mesh_id]
  TimedOut = 47,    // idle too long, or no hello in time; the daemon then closes [busy, hello_required]
  Internal = 63,    // a failure inside the daemon (GL error, out of memory)
};

bool is_framing_error(ErrorCode code);
// "bad_magic", "truncated_body", ...; "unknown" for a value this library does not know.
std::string_view error_code_name(ErrorCode code);
// True for the values listed above (an error message carrying another value is invalid).
bool is_known_error_code(uint32_t value);

struct FramingError {
  ErrorCode code = ErrorCode::BadMagic;
  std::string detail;  // one line: what was found where
};

struct MessageError {
  ErrorCode code = ErrorCode::InvalidField;
  std::string detail;  // one line naming the message and field: "render.width 0 is outside [1, 8192]"
};

// A decoded value or the MessageError that stopped it.
template <class T>
using DecodeResult = Expected<T, MessageError>;

}  // namespace envmap::protocol
