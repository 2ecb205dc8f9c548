// Encoding messages into frames and decoding frame bodies into messages (SPEC.md §5). No I/O.
//
//   std::vector<uint8_t> bytes = encode(Render{.width = 256, .height = 256}, /*request_id=*/7);
//   ...
//   DecodeResult<Request> request = decode_request(frame, limits);
//   if (!request) send(encode(make_error_reply(request.error(), frame.header.type), frame.header.request_id));
//
// The encoder does not validate (a test can build hostile frames with it); call validate() to learn
// locally what the peer's decoder would say. The decoder checks every length and count with 64-bit
// arithmetic against the limits before it reads or allocates, then validates every field, so a
// message it returns obeys every rule of SPEC.md. Any frame it accepts re-encodes to the same bytes.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>
#include <variant>
#include <vector>

#include "protocol/errors.h"
#include "protocol/frame.h"
#include "protocol/frame_reader.h"
#include "protocol/limits.h"
#include "protocol/messages.h"

namespace envmap::protocol {

template <class T>
concept MessageStruct = requires {
  message_type_of<T>();
};

// Appends one whole frame (header and body) to `out`. The header's fd flag is set for a frame message
// with memfd delivery; the caller then passes the fd with the frame's first byte (SPEC.md §6).
// Throws std::length_error if the body would not fit the header's 32-bit length.
template <MessageStruct T>
void encode_append(const T& message, uint64_t request_id, std::vector<uint8_t>& out);
void encode_append(const Message& message, uint64_t request_id, std::vector<uint8_t>& out);

template <MessageStruct T>
std::vector<uint8_t> encode(const T& message, uint64_t request_id) {
  std::vector<uint8_t> out;
  encode_append(message, request_id, out);
  return out;
}
std::vector<uint8_t> encode(const Message& message, uint64_t request_id);

// Any message, either direction (a proxy, the fuzzer, tests). The header is one FrameReader yielded
// (its magic, framing version and length already checked); the body is its whole body. `version` is
// the connection's negotiated protocol version: it matters only to frame and uv_buffer, whose version 2
// layout carries the environment generation, upload_environment, whose version 2 layout carries an
// exposure and may hold HDR images, and render and get_uvs, whose version 3 layout carries the
// request's quality (hello_reply's layout follows its own version field; every other layout is the
// same in every version).
DecodeResult<Message> decode_message(const FrameHeader& header, std::span<const uint8_t> body,
                                     const Limits& limits = Limits{}, uint32_t version = kMinProtocolVersion);
inline DecodeResult<Message> decode_message(const Frame& frame, const Limits& limits = Limits{},
                                            uint32_t version = kMinProtocolVersion) {
  return decode_message(frame.header, frame.body, limits, version);
}
// The daemon's side: a reply type is WrongDirection. `version` as decode_message's (of the requests,
// upload_environment's, render's and get_uvs's layouts depend on it).
DecodeResult<Request> decode_request(const Frame& frame, const Limits& limits = Limits{},
                                     uint32_t version = kMinProtocolVersion);
// The client's side: a request type is WrongDirection. `version` as decode_message's: pass the one
// hello_reply chose (hello_reply itself needs none: its first field is its version).
DecodeResult<Reply> decode_reply(const Frame& frame, const Limits& limits = Limits{},
                                 uint32_t version = kMinProtocolVersion);

// The field rules the decoder applies after parsing (finite floats, ranges, limits, consistency).
template <MessageStruct T>
std::optional<MessageError> validate(const T& message, const Limits& limits = Limits{});
std::optional<MessageError> validate(const Message& message, const Limits& limits = Limits{});

// The error message for a failed request or a broken stream (send it with the request's id, or 0).
// The detail is cut at a character boundary to the sender's max_string_bytes.
ErrorReply make_error_reply(const MessageError& error, uint16_t failed_type, const Limits& limits = Limits{});
ErrorReply make_error_reply(const FramingError& error, const Limits& limits = Limits{});

}  // namespace envmap::protocol
