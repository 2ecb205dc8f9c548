// The daemon's transport: its listening sockets, the connections (Sessions) they accept, framing,
// output and the per-connection timers. It knows bytes, frames and connection limits, and nothing of
// what a request means: every complete request frame goes to a RequestSink (RequestHandler in the
// daemon, a fake in transport_test.cpp), so the transport is tested over real sockets without GL.
// Event-loop thread only.
//
// Policies (each documented in envmapd --help and in SPEC.md §10):
//  * Connections: max_clients in all and max_connections_per_peer per uid; past either a new
//    connection gets one busy error (request id 0) and is closed. Fairness within one uid: at the
//    per-peer limit, when the peer holds connections that have not said hello, the oldest of them
//    (preferring one with nothing unread, i.e. not about to say it) gets a busy error and is closed
//    instead, so a client that says hello is never locked out by its own uid's silent connections.
//    No hello within hello_timeout: an error, closed. idle_timeout (when set): an error, closed.
//  * Bodies: only uploads may carry large bodies. Every type's ceiling is checked from its header
//    (protocol/body_limits.h); a body over it is refused at once and discarded unread into memory.
//    An upload's header within its ceiling is then offered to the sink (memory and mesh slots).
//  * Backpressure: while more than read_pause_bytes of a client's replies are unsent, or while its
//    job is in flight and a whole frame waits, its requests are not read. A reply that does not fit
//    max_output_bytes is replaced by a limit_exceeded error; output that makes no progress for
//    stall_timeout disconnects that client only.
//  * Events (version 2): pushed to the connections subscribed to their kind, coalesced per connection
//    (pending_events.h) and written only while its output queue is empty, so a slow subscriber never
//    makes the daemon queue more than one event of each kind.
//  * A message error gets an error reply and the connection stays usable; a framing error gets an
//    error (request id 0) and the connection is closed once it has been sent. Error frames bypass
//    the output bound: a connection is never dropped without one.
//  * Sockets: those the service manager passes (socket activation) are used as they are; the daemon
//    binds its own Unix socket (and TCP when configured) only when none is passed.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/event_loop.h"
#include "kiosk/notifier.h"
#include "protocol/codec.h"
#include "protocol/frame_reader.h"
#include "protocol/messages.h"
#include "server/config.h"
#include "server/job_outcome.h"
#include "server/listener.h"
#include "server/session.h"

namespace envmap::server {

// What the transport hands on: whatever concerns the meaning of a request.
class RequestSink {
 public:
  virtual ~RequestSink() = default;
  // The header of an upload whose body is within its type's ceiling, before the body arrives:
  // reserve what it will cost, or say why not (the transport answers it and discards the body).
  virtual std::optional<protocol::MessageError> admit_upload(Session& s, const protocol::FrameHeader& header) = 0;
  // A complete request frame, in the order the connection sent them. While s.awaiting_job is set the
  // transport hands no further frame of this connection (the sink calls handle_buffered once done).
  virtual void on_frame(Session& s, protocol::Frame& frame) = 0;
  // Whether the connection has work waiting outside the session (a pending render): it is not idle.
  virtual bool has_pending_work(const Session& s) const = 0;
  // The connection is being closed: stop what it has in flight, drop what it holds.
  virtual void on_session_closed(Session& s) = 0;
};

class Transport {
 public:
  // `config` and `loop` outlive the transport; `stats` are the daemon's counters (bytes, clients,
  // requests and errors are counted here).
  Transport(const ServerConfig& config, EventLoop& loop, protocol::StatsReply& stats);
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  // Starts accepting: on the passed sockets when there are any, else on the daemon's own (the
  // configured Unix socket, and TCP when configured). Complete frames go to `sink` from here on.
  Status listen(RequestSink& sink, std::vector<kiosk::PassedSocket> passed);
  // No new connections (shutdown): the listeners go, the socket file is unlinked.
  void stop_listening();
  const std::string& socket_path() const { return socket_path_; }
  std::optional<uint16_t> tcp_port() const { return tcp_port_; }

  // The live connection with this id, or null (it closed, or is about to).
  Session* find(ClientId id);
  // Open connections, dead ones not yet closed included.
  size_t size() const { return sessions_.size(); }
  size_t connections_of(const PeerKey& peer) const;
  template <class Visit>
  void for_each_session(Visit&& visit) {
    for (auto& [id, s] : sessions_) visit(*s);
  }
  template <class Visit>
  void for_each_session(Visit&& visit) const {
    for (const auto& [id, s] : sessions_) visit(static_cast<const Session&>(*s));
  }
  // No live connection has output unsent (shutdown waits for it).
  bool all_sent() const;

  // Hands the connection's buffered frames to the sink until it waits for a job or has none left.
  void handle_buffered(Session& s);
  // The stall, hello and idle timeouts (every tick of the loop).
  void check_timers();
  // Closes the connections marked dead (and updates what the others wait for): once per iteration.
  void close_dead_sessions();

  // Replies. A reply that does not fit the output bound becomes a limit_exceeded error; an error
  // code a version 1 connection does not know becomes its nearest version 1 meaning.
  template <class T>
  void send(Session& s, const T& message, uint64_t request_id) {
    if (s.dead) return;
    std::vector<uint8_t> bytes = s.output.take_buffer();  // reuses a sent reply's memory
    protocol::encode_append(message, request_id, bytes);
    JobOutcome outcome;
    outcome.reply = std::move(bytes);
    queue_reply(s, request_id, static_cast<uint16_t>(protocol::message_type_of<T>()), std::move(outcome));
  }
  void queue_reply(Session& s, uint64_t request_id, uint16_t type, JobOutcome outcome);
  void send_error(Session& s, uint64_t request_id, protocol::ErrorCode code, uint16_t failed_type, std::string detail);
  void send_error(Session& s, uint64_t request_id, uint16_t failed_type, const protocol::MessageError& error);
  // An event for every live connection subscribed to its kind (request id 0, SPEC.md §5.19).
  void raise_event(const protocol::Event& event);

 private:
  Status take_passed_sockets(std::vector<kiosk::PassedSocket> passed);
  Status bind_own_sockets();
  Status add_listener(int fd);
  void on_accept(int listen_fd);
  void refuse_connection(UniqueFd fd, const std::string& why);
  // At the per-peer limit: closes `peer`'s oldest connection without hello, with a busy error; false
  // when every one of its connections has said hello.
  bool evict_silent_connection(const PeerKey& peer);
  std::optional<protocol::MessageError> admit_body(Session& s, const protocol::FrameHeader& header);
  std::optional<protocol::MessageError> body_refusal(Session& s, const protocol::FrameHeader& header);
  void on_session_event(Session& s, uint32_t events);
  bool reading_paused(const Session& s) const;
  void read_requests(Session& s);
  void flush(Session& s);
  // Writes the connection's pending events once its output queue is empty.
  void deliver_events(Session& s);
  void update_interest(Session& s);
  void close_session(Session& s);

  const ServerConfig& config_;
  EventLoop& loop_;
  protocol::StatsReply& stats_;
  RequestSink* sink_ = nullptr;  // set by listen()

  std::optional<UnixListener> unix_;
  std::vector<UniqueFd> passed_;  // listening sockets the service manager passed
  std::string socket_path_;
  UniqueFd tcp_;
  std::optional<uint16_t> tcp_port_;
  std::vector<EventLoop::Token> listener_tokens_;

  std::unordered_map<ClientId, std::unique_ptr<Session>> sessions_;
  ClientId next_client_ = 1;
  std::vector<uint8_t> read_scratch_ = std::vector<uint8_t>(64 << 10);
};

}  // namespace envmap::server
