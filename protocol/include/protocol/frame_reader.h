// The incremental framer: takes bytes as they arrive, in any split, and yields whole frames or the
// framing error that broke the stream. No I/O of its own: the caller reads the socket and feeds.
//
//   reader.feed(std::span(buffer, n));
//   for (;;) {
//     ReadStep step = reader.next();
//     if (auto* frame = std::get_if<Frame>(&step)) handle(*frame);          // decode_request(...)
//     else if (auto* refused = std::get_if<RefusedFrame>(&step)) answer(refused->header, refused->error);
//     else if (auto* error = std::get_if<FramingError>(&step)) { reply_and_close(*error); break; }
//     else break;                                                           // NeedMoreBytes
//   }
//
// Header fields are checked as soon as their bytes arrive (a wrong magic is reported after the
// first wrong byte, not after 24), and a body's memory grows with the bytes actually received, so a
// header that announces a large body costs nothing until the body comes.
//
// A body policy goes further: it sees each header as soon as it is complete and may refuse the frame
// there (body_limits.h has the daemon's). A refused frame's body is still consumed, since the stream
// must stay at a frame boundary, but it is dropped as it arrives instead of stored: a peer announcing
// 512 MiB of ping costs the receiver nothing, and the connection stays usable.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <variant>
#include <vector>

#include "protocol/errors.h"
#include "protocol/frame.h"
#include "protocol/limits.h"

namespace envmap::protocol {

struct NeedMoreBytes {};

// A frame the body policy refused from its header: its body was read past and dropped. It comes in
// stream order among the frames; the receiver answers it with `error` (the request's id is in the
// header) as it would a message error, and takes an fd from its queue if the header says one came.
struct RefusedFrame {
  FrameHeader header;
  MessageError error;
};

using ReadStep = std::variant<NeedMoreBytes, Frame, FramingError, RefusedFrame>;

// Called once per frame, as soon as its 24-byte header is complete and has passed the framing checks:
// an error refuses the frame (its body is then skipped, not stored), nothing accepts it.
using BodyPolicy = std::function<std::optional<MessageError>(const FrameHeader&)>;

class FrameReader {
 public:
  explicit FrameReader(const Limits& limits = Limits{});

  // Consumes all of `bytes`. After a framing error the rest of the stream is ignored: nothing after
  // a broken frame can be trusted to be a frame boundary.
  void feed(std::span<const uint8_t> bytes);

  // The oldest whole frame or refused frame; else the framing error, if the stream broke (on this and
  // every later call); else NeedMoreBytes. Frames completed before the error are all yielded first.
  ReadStep next();

  // Without a policy (the default) every well-framed frame is stored and yielded whole. A new policy
  // applies from the next header on.
  void set_body_policy(BodyPolicy policy) { policy_ = std::move(policy); }

  bool broken() const { return error_.has_value(); }
  // True while part of a frame is buffered or being skipped: a disconnect now cuts a message short.
  bool mid_frame() const { return header_filled_ > 0; }
  // Frames and refused frames that next() will yield before it needs more bytes.
  size_t frames_ready() const { return ready_.size(); }
  // Bytes held: frames ready plus the partial one, for a caller that bounds a connection's memory. A
  // refused frame holds only its header, however long its body.
  size_t buffered_bytes() const;
  const Limits& limits() const { return limits_; }

 private:
  std::optional<FramingError> check_header_prefix() const;
  void finish_frame();

  Limits limits_;
  BodyPolicy policy_;
  std::array<uint8_t, kHeaderSize> header_bytes_{};
  size_t header_filled_ = 0;
  FrameHeader header_;
  std::vector<uint8_t> body_;
  uint64_t body_received_ = 0;           // of the current frame, stored or not
  std::optional<MessageError> refusal_;  // the policy's verdict on the current frame
  std::deque<std::variant<Frame, RefusedFrame>> ready_;
  size_t ready_bytes_ = 0;
  uint64_t stream_offset_ = 0;  // of the current frame's first byte, for error details
  std::optional<FramingError> error_;
};

}  // namespace envmap::protocol
