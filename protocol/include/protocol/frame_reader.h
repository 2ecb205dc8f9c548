// The incremental framer: takes bytes as they arrive, in any split, and yields whole frames or the
// framing error that broke the stream. No I/O of its own: the caller reads the socket and feeds.
//
//   reader.feed(std::span(buffer, n));
//   for (;;) {
//     ReadStep step = reader.next();
//     if (auto* frame = std::get_if<Frame>(&step)) handle(*frame);          // decode_request(...)
//     else if (auto* error = std::get_if<FramingError>(&step)) { reply_and_close(*error); break; }
//     else break;                                                           // NeedMoreBytes
//   }
//
// Header fields are checked as soon as their bytes arrive (a wrong magic is reported after the
// first wrong byte, not after 24), and a body's memory grows with the bytes actually received, so a
// header that announces a large body costs nothing until the body comes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <variant>
#include <vector>

#include "protocol/errors.h"
#include "protocol/frame.h"
#include "protocol/limits.h"

namespace envmap::protocol {

struct NeedMoreBytes {};
using ReadStep = std::variant<NeedMoreBytes, Frame, FramingError>;

class FrameReader {
 public:
  explicit FrameReader(const Limits& limits = Limits{});

  // Consumes all of `bytes`. After a framing error the rest of the stream is ignored: nothing after
  // a broken frame can be trusted to be a frame boundary.
  void feed(std::span<const uint8_t> bytes);

  // The oldest whole frame; else the framing error, if the stream broke (on this and every later
  // call); else NeedMoreBytes. Frames completed before the error are all yielded first.
  ReadStep next();

  bool broken() const { return error_.has_value(); }
  // True while part of a frame is buffered: a disconnect now cuts a message short.
  bool mid_frame() const { return header_filled_ > 0; }
  size_t frames_ready() const { return ready_.size(); }
  // Bytes held: frames ready plus the partial one, for a caller that bounds a connection's memory.
  size_t buffered_bytes() const;
  const Limits& limits() const { return limits_; }

 private:
  std::optional<FramingError> check_header_prefix() const;
  void finish_frame();

  Limits limits_;
  std::array<uint8_t, kHeaderSize> header_bytes_{};
  size_t header_filled_ = 0;
  FrameHeader header_;
  std::vector<uint8_t> body_;
  std::deque<Frame> ready_;
  size_t ready_bytes_ = 0;
  uint64_t stream_offset_ = 0;  // of the current frame's first byte, for error details
  std::optional<FramingError> error_;
};

}  // namespace envmap::protocol
