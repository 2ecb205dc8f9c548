// Server::send, shared by the files that make replies (a template, so defined where it is used).
// The replies encoded here are the small ones of the cheap requests; frames and UV buffers come
// encoded from their jobs (Server::queue_reply).
#pragma once

#include <string>

#include "protocol/codec.h"
#include "server/log.h"
#include "server/server.h"

namespace envmap::server {

template <class T>
void Server::send(Session& s, const T& message, uint64_t request_id) {
  if (s.dead) return;
  std::vector<uint8_t> bytes = s.output.take_buffer();  // reuses a sent reply's memory
  protocol::encode_append(message, request_id, bytes);
  JobOutcome outcome;
  outcome.reply = std::move(bytes);
  queue_reply(s, request_id, static_cast<uint16_t>(protocol::message_type_of<T>()), std::move(outcome));
}

}  // namespace envmap::server
