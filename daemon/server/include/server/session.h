// One client connection: its socket, the protocol framer that splits its byte stream, its bounded
// output queue, its protocol state (hello done, version), and what it has in flight (jobs, memfd
// frames, the body being received) so that all of it can be cancelled and released when it closes.
// The Transport owns sessions and drives them from the event loop thread; a session does no request
// handling itself.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "common/cancel.h"
#include "common/event_loop.h"
#include "common/unique_fd.h"
#include "protocol/frame_reader.h"
#include "server/memory_budget.h"
#include "server/output_queue.h"
#include "server/peer.h"
#include "server/pending_events.h"

namespace envmap::server {

struct Session {
  using Clock = std::chrono::steady_clock;
  Session(ClientId client_id, UniqueFd sock, bool unix_socket, PeerKey peer_key, const protocol::Limits& limits,
          size_t max_output)
      : id(client_id),
        socket(std::move(sock)),
        can_pass_fds(unix_socket),
        peer(peer_key),
        reader(limits),
        output(max_output) {}

  ClientId id;
  UniqueFd socket;
  bool can_pass_fds;  // Unix socket: memfd delivery is offered
  PeerKey peer;       // for the per-peer limits
  EventLoop::Token token = 0;
  protocol::FrameReader reader;
  OutputQueue output;
  bool hello_done = false;
  uint32_t version = 0;
  std::string name = "client";  // "client 3 (envmapctl)" once hello names it
  bool closing = false;         // no more requests; close once the output is sent
  bool dead = false;            // close at the end of this loop iteration
  bool evicted = false;         // closed without hello to make room for its peer: not counted against it
  uint32_t interest = 0;        // the epoll events asked for now
  Clock::time_point connected_at = Clock::now();
  Clock::time_point last_activity = connected_at;  // a request read or a reply written (idle timeout)
  Clock::time_point last_progress = connected_at;  // output written (stall timeout)

  // Requests take effect in the order they arrive: while a request that changes or reads the shared
  // state (upload, select_scene, get_uvs) is in flight on a worker, this connection's later requests
  // wait in its reader (renders are queued as usual, one pending, supersedable).
  bool awaiting_job = false;
  std::deque<Reservation> inputs;  // upload bodies received or arriving, reserved from their headers, in order
  std::vector<std::shared_ptr<CancelToken>> jobs;  // long jobs in flight: cancelled on close and SIGTERM
  // Renders in flight: one, or two GL renders when the older has left the UV stage for its draw
  // (work_queue.h: the next one's UV buffer is made meanwhile).
  int renders_in_flight = 0;
  bool render_in_uv_stage = false;            // the newest one is still in the UV stage
  std::shared_ptr<CancelToken> render_token;  // the newest one's (a newer render cancels a trace)
  bool render_is_trace = false;
  // memfd frames of the renders in flight, which will join memfd_frames: counted against the
  // connection's max_memfd_frames and max_memfd_bytes before the next render starts.
  uint32_t memfd_renders_in_flight = 0;
  uint64_t memfd_bytes_in_flight = 0;

  // memfd frames delivered and not yet released (SPEC.md §6).
  struct MemfdFrame {
    uint64_t sequence = 0;
    uint64_t stream_end = 0;  // the output stream offset just past the frame message
    Reservation memory;
  };
  std::deque<MemfdFrame> memfd_frames;
  // Version 2 events (SPEC.md §5.19): the kinds subscribed to (EventKind bits) and those raised and
  // not yet written, one slot per kind.
  uint32_t event_mask = 0;
  PendingEvents pending_events;
  uint64_t memfd_bytes() const {
    uint64_t n = 0;
    for (const MemfdFrame& f : memfd_frames) n += f.memory.bytes();
    return n;
  }
};

}  // namespace envmap::server
