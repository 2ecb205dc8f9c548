// Queuing replies on a connection: the output bound, the error codes a version 1 connection knows,
// and the memfd frames that stay in flight once sent (SPEC.md §6). Event-loop thread only.
#include <string>

#include "protocol/codec.h"
#include "server/log.h"
#include "server/server.h"

namespace envmap::server {

using protocol::ErrorCode;

namespace {

// Version 2 added codes a version 1 client cannot know; it gets the nearest version 1 meaning.
ErrorCode for_version(ErrorCode code, uint32_t version) {
  if (version >= 2) return code;
  switch (code) {
    case ErrorCode::OverBudget: return ErrorCode::Busy;
    case ErrorCode::NotOwner: return ErrorCode::UnknownMeshId;
    case ErrorCode::TimedOut: return ErrorCode::Busy;
    default: return code;
  }
}

}  // namespace

void Server::send_error(Session& s, uint64_t request_id, uint16_t failed_type, const protocol::MessageError& error) {
  send_error(s, request_id, error.code, failed_type, error.detail);
}

void Server::send_error(Session& s, uint64_t request_id, ErrorCode code, uint16_t failed_type, std::string detail) {
  if (s.dead) return;
  ++stats_.message_errors;
  log_debug(s.name + ": " + std::string(protocol::error_code_name(code)) + ": " + detail);
  const protocol::MessageError error{for_version(code, s.version), std::move(detail)};
  // Small, and a connection is never dropped without one: error frames bypass the output bound.
  s.output.push_unbounded(protocol::encode(protocol::make_error_reply(error, failed_type, config_.limits), request_id));
  flush(s);
}

void Server::queue_reply(Session& s, uint64_t request_id, uint16_t type, JobOutcome outcome) {
  if (s.dead) return;
  if (outcome.error) return send_error(s, request_id, type, *outcome.error);
  const size_t size = outcome.reply.size();
  const bool memfd = outcome.fd.valid();
  Reservation memfd_memory = std::move(outcome.memfd_memory);
  if (!s.output.push(std::move(outcome.reply), std::move(outcome.fd), std::move(outcome.reply_memory))) {
    // The documented policy for a client that does not read its replies: this reply is replaced by
    // an error saying why (the client learns it must read, or ask for less), and the connection
    // stays; one that makes no progress at all is closed by the stall timeout.
    log_warning(s.name + ": reply of " + std::to_string(size) + " bytes does not fit its output queue (" +
                std::to_string(s.output.bytes_queued()) + " of " + std::to_string(s.output.max_bytes()) + " bytes unsent)");
    return send_error(s, request_id, ErrorCode::LimitExceeded, type,
                      "the reply (" + std::to_string(size) + " bytes) does not fit this connection's output bound (" +
                          std::to_string(s.output.max_bytes() - std::min(s.output.max_bytes(), s.output.bytes_queued())) +
                          " bytes free; max_output_bytes): read the replies already sent");
  }
  if (memfd) s.memfd_frames.push_back(Session::MemfdFrame{outcome.frame_sequence, s.output.bytes_pushed(), std::move(memfd_memory)});
  flush(s);
}

}  // namespace envmap::server
