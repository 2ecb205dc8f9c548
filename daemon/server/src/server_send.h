// Server::send, shared by the files that make replies (a template, so defined where it is used).
#pragma once

#include <string>

#include "protocol/codec.h"
#include "server/log.h"
#include "server/server.h"

namespace envmap::server {

template <class T>
void Server::send(Session& s, const T& message, uint64_t request_id, UniqueFd fd) {
  if (s.dead) return;
  std::vector<uint8_t> bytes = s.output.take_buffer();  // reuses a sent reply's memory
  protocol::encode_append(message, request_id, bytes);
  const size_t size = bytes.size();
  if (!s.output.push(std::move(bytes), std::move(fd))) {
    // The documented policy for a client that does not read its replies.
    log_warning(s.name + ": reply of " + std::to_string(size) + " bytes does not fit its output queue (" +
                std::to_string(s.output.bytes_queued()) + " of " + std::to_string(s.output.max_bytes()) +
                " bytes unsent); disconnecting");
    s.dead = true;
    return;
  }
  flush(s);
}

}  // namespace envmap::server
