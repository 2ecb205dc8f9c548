// One client connection: its socket, the protocol framer that splits its byte stream, its bounded
// output queue, and its protocol state (hello done, version). The Server owns sessions and drives them
// from the event loop; a session does no request handling itself.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "protocol/frame_reader.h"
#include "server/event_loop.h"
#include "server/output_queue.h"
#include "server/render_scheduler.h"
#include "server/unique_fd.h"

namespace envmap::server {

struct Session {
  Session(ClientId client_id, UniqueFd sock, bool unix_socket, const protocol::Limits& limits, size_t max_output)
      : id(client_id), socket(std::move(sock)), can_pass_fds(unix_socket), reader(limits), output(max_output) {}

  ClientId id;
  UniqueFd socket;
  bool can_pass_fds;                 // Unix socket: memfd delivery is offered
  EventLoop::Token token = 0;
  protocol::FrameReader reader;
  OutputQueue output;
  bool hello_done = false;
  uint32_t version = 0;
  std::string name = "client";       // "client 3 (envmapctl)" once hello names it
  bool closing = false;              // no more requests; close once the output is sent
  bool dead = false;                 // close at the end of this loop iteration
  uint32_t interest = 0;             // the epoll events asked for now
  std::chrono::steady_clock::time_point last_progress = std::chrono::steady_clock::now();
};

}  // namespace envmap::server
