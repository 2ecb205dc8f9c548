// The transport side of the daemon: accepting (with the connection limits), reading and framing
// (with the per-type body limits, checked from each header), writing, and the per-connection timers
// (hello deadline, idle timeout, stalled output). Event-loop thread only.
#include <sys/ioctl.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "protocol/body_limits.h"
#include "protocol/codec.h"
#include "server/log.h"
#include "server/server.h"
#include "server_send.h"
#include "server/socket_io.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using Clock = std::chrono::steady_clock;

namespace {
constexpr int kReadsPerEvent = 16;  // 1 MiB per client per loop iteration, then others get a turn
constexpr int kAcceptsPerEvent = 16;

// Peak memory of an upload while it is received and decoded, per byte of body: the body itself, and
// for a mesh the decoded arrays and the Mesh they become (both about the size of the body).
uint64_t upload_input_bytes(protocol::MessageType type, uint64_t body) {
  return type == protocol::MessageType::UploadMesh ? 3 * body : body;
}
}  // namespace

Session* Server::find(ClientId id) {
  auto it = sessions_.find(id);
  return it == sessions_.end() || it->second->dead ? nullptr : it->second.get();
}

size_t Server::connections_of(const PeerKey& peer) const {
  size_t n = 0;
  for (const auto& [id, s] : sessions_)
    if (!s->dead && s->peer == peer) ++n;
  return n;
}

void Server::refuse_connection(UniqueFd fd, const std::string& why) {
  // A client that is turned away learns why: one error frame (request id 0), written straight into
  // the fresh socket's empty buffer, then the connection is closed.
  log_warning("refusing a connection: " + why);
  const std::vector<uint8_t> bytes =
      protocol::encode(protocol::make_error_reply(protocol::MessageError{ErrorCode::Busy, why}, 0, config_.limits), 0);
  (void)write_with_fd(fd.get(), bytes);
  ::shutdown(fd.get(), SHUT_WR);
}

void Server::on_accept(int listen_fd) {
  for (int i = 0; i < kAcceptsPerEvent; ++i) {  // a burst of connections, but not forever
    Result<UniqueFd> fd = accept_connection(listen_fd);
    if (!fd) {
      log_warning(fd.error().message);  // EMFILE and friends: the daemon goes on
      return;
    }
    if (!fd->valid()) return;
    const bool unix_socket = is_unix_socket(fd->get());
    const PeerKey peer = peer_of(fd->get(), unix_socket);
    if (sessions_.size() >= config_.max_clients) {
      refuse_connection(std::move(fd.value()), std::to_string(sessions_.size()) + " clients connected already (max_clients); retry later");
      continue;
    }
    if (connections_of(peer) >= config_.max_connections_per_peer) {
      refuse_connection(std::move(fd.value()), describe(peer) + " has " + std::to_string(config_.max_connections_per_peer) +
                                                   " connections already (max_connections_per_peer)");
      continue;
    }
    const ClientId id = next_client_++;
    auto session = std::make_unique<Session>(id, std::move(fd.value()), unix_socket, peer, config_.limits, config_.max_output_bytes);
    session->name = "client " + std::to_string(id);
    Session* raw = session.get();
    raw->reader.set_body_policy([this, raw](const protocol::FrameHeader& h) { return admit_body(*raw, h); });
    Result<EventLoop::Token> t = loop_->add(raw->socket.get(), EPOLLIN, [this, raw](uint32_t ev) { on_session_event(*raw, ev); });
    if (!t) {
      log_warning(t.error().message);
      continue;
    }
    raw->token = t.value();
    raw->interest = EPOLLIN;
    sessions_.emplace(id, std::move(session));
    ++stats_.clients_total;
    log_debug(raw->name + " connected (" + describe(peer) + ")");
  }
}

std::optional<protocol::MessageError> Server::admit_body(Session& s, const protocol::FrameHeader& h) {
  // Called by the framer as soon as a header is complete: a body that this type cannot have, or
  // that the budget cannot take, is refused now and discarded as it arrives, never stored. The
  // client hears it at once, not after it has sent the whole body (the framer's RefusedFrame, which
  // comes once the body has been read past, is then only counted: handle_buffered).
  std::optional<protocol::MessageError> refused = body_refusal(s, h);
  if (refused) send_error(s, h.request_id, h.type, *refused);
  return refused;
}

std::optional<protocol::MessageError> Server::body_refusal(Session& s, const protocol::FrameHeader& h) {
  const std::optional<uint64_t> ceiling = protocol::max_request_body_bytes(h.type, config_.limits);
  if (!ceiling) {
    // Unknown or reply types: small bodies go to the decoder, which names the problem exactly.
    if (h.body_length <= 4096) return std::nullopt;
    const bool known = protocol::is_known_message_type(h.type);
    return protocol::MessageError{known ? ErrorCode::WrongDirection : ErrorCode::UnknownMessageType,
                                  "message type " + std::to_string(h.type) + " with a " + std::to_string(h.body_length) +
                                      "-byte body: not a request the daemon takes; body discarded"};
  }
  if (h.body_length > *ceiling)
    return protocol::MessageError{ErrorCode::LimitExceeded, std::string(protocol::message_type_name(h.message_type())) + " body of " +
                                                                std::to_string(h.body_length) + " bytes: this type has at most " +
                                                                std::to_string(*ceiling) + "; body discarded"};
  const auto type = h.message_type();
  if (type != protocol::MessageType::UploadMesh && type != protocol::MessageType::UploadEnvironment) return std::nullopt;
  // Reserved whatever the connection's state: handle_frame may still refuse it (no hello yet,
  // shutting down) and the reservation then goes with the frame.
  if (type == protocol::MessageType::UploadMesh) {
    // The mesh will be about as large as its body: the per-peer share is checked before it arrives.
    switch (meshes_.admits(s.peer, h.body_length)) {
      case MeshTable::Refusal::None: break;
      case MeshTable::Refusal::NoSlot:
        return protocol::MessageError{ErrorCode::Busy, "every mesh slot is taken (max_meshes); release one"};
      case MeshTable::Refusal::PeerCount:
        return protocol::MessageError{ErrorCode::OverBudget, describe(s.peer) + " holds " + std::to_string(meshes_.live_of(s.peer)) +
                                                                 " meshes already (max_meshes_per_peer); release one"};
      case MeshTable::Refusal::PeerBytes:
        return protocol::MessageError{ErrorCode::OverBudget, describe(s.peer) + " holds " + format_bytes(meshes_.bytes_of(s.peer)) +
                                                                 " of meshes; this one would pass max_mesh_bytes_per_peer = " +
                                                                 format_bytes(meshes_.limits().max_bytes_per_peer)};
    }
  }
  const uint64_t wanted = upload_input_bytes(type, h.body_length);
  Reservation r = budget_.try_reserve(MemoryUse::Input, wanted);
  if (r.empty()) return protocol::MessageError{ErrorCode::OverBudget, budget_.refusal("this upload", wanted) + "; body discarded"};
  s.inputs.push_back(std::move(r));
  return std::nullopt;
}

void Server::on_session_event(Session& s, uint32_t events) {
  if (s.dead) return;
  if (events & EPOLLOUT) flush(s);
  if ((events & (EPOLLIN | EPOLLHUP | EPOLLRDHUP)) && !s.dead) read_requests(s);
  if ((events & EPOLLERR) && !s.dead) {
    log_debug(s.name + ": socket error");
    s.dead = true;
  }
  if (!s.dead) update_interest(s);
}

bool Server::reading_paused(const Session& s) const {
  // Backpressure on a client that does not read its replies, and on one whose requests wait for its
  // job: it may finish sending a frame, but whole frames are not piled up behind the job.
  return s.output.bytes_queued() > config_.read_pause_bytes || (s.awaiting_job && s.reader.frames_ready() > 0);
}

void Server::read_requests(Session& s) {
  for (int i = 0; i < kReadsPerEvent && !s.dead && !s.closing; ++i) {
    if (reading_paused(s)) return;
    std::vector<UniqueFd> fds;
    const ReadResult r = read_with_fds(s.socket.get(), read_scratch_, fds);
    // No request of this protocol carries a descriptor: whatever arrived is closed right here.
    if (!fds.empty()) log_debug(s.name + ": closed " + std::to_string(fds.size()) + " unexpected file descriptor(s)");
    if (r.status == IoStatus::WouldBlock) return;
    if (r.status != IoStatus::Ok) {
      if (s.reader.mid_frame()) log_info(s.name + " disconnected in the middle of a message");
      else log_debug(s.name + " disconnected");
      s.dead = true;
      return;
    }
    stats_.bytes_received += r.bytes;
    s.last_activity = Clock::now();
    s.reader.feed(std::span<const uint8_t>(read_scratch_.data(), r.bytes));
    handle_buffered(s);
  }
}

void Server::handle_buffered(Session& s) {
  while (!s.dead && !s.closing && !s.awaiting_job) {
    protocol::ReadStep step = s.reader.next();
    if (auto* frame = std::get_if<protocol::Frame>(&step)) {
      handle_frame(s, *frame);
    } else if (std::holds_alternative<protocol::RefusedFrame>(step)) {
      ++stats_.requests_total;  // answered from its header already (admit_body)
    } else if (auto* err = std::get_if<protocol::FramingError>(&step)) {
      ++stats_.framing_errors;
      log_info(s.name + ": framing error, closing: " + err->detail);
      s.output.push_unbounded(protocol::encode(protocol::make_error_reply(*err, config_.limits), 0));
      flush(s);
      s.closing = true;
      return;
    } else {
      return;
    }
  }
}

void Server::flush(Session& s) {
  if (s.dead || s.output.empty()) return;
  const uint64_t before = s.output.bytes_sent();
  int err = 0;
  const OutputQueue::Flush f = s.output.flush(s.socket.get(), &err);
  stats_.bytes_sent += s.output.bytes_sent() - before;
  if (s.output.bytes_sent() != before) s.last_progress = s.last_activity = Clock::now();
  if (f == OutputQueue::Flush::Closed || f == OutputQueue::Flush::Error) {
    if (f == OutputQueue::Flush::Error) log_info(s.name + ": write failed: " + std::strerror(err));
    s.dead = true;
  }
}

void Server::update_interest(Session& s) {
  if (s.dead) return;
  if (s.closing && s.output.empty()) {
    s.dead = true;  // the framing error (or the last reply) is out: close
    return;
  }
  uint32_t want = 0;
  if (!s.closing && !reading_paused(s)) want |= EPOLLIN;
  if (!s.output.empty()) {
    want |= EPOLLOUT;
    // A fresh wait for the peer starts now (stall detection measures progress from here).
    if (!(s.interest & EPOLLOUT)) s.last_progress = Clock::now();
  }
  if (want == s.interest) return;
  if (Status st = loop_->modify(s.token, want); !st) {
    log_warning(s.name + ": " + st.error().message);
    s.dead = true;
    return;
  }
  s.interest = want;
}

void Server::check_timers() {
  const auto now = Clock::now();
  for (auto& [id, s] : sessions_) {
    if (s->dead || s->closing) continue;
    if (!s->output.empty() && now - s->last_progress > config_.stall_timeout) {
      log_warning(s->name + ": " + std::to_string(s->output.bytes_queued()) + " bytes unread for longer than the stall timeout; disconnecting");
      s->dead = true;
      continue;
    }
    if (!s->hello_done && now - s->connected_at > config_.hello_timeout) {
      log_info(s->name + ": no hello within the hello timeout; closing");
      send_error(*s, 0, ErrorCode::HelloRequired, 0,
                 "no hello within " + std::to_string(config_.hello_timeout.count()) + " ms (hello_timeout); closing");
      s->closing = true;
      continue;
    }
    const bool idle = s->hello_done && s->output.empty() && s->jobs.empty() && !s->render_in_flight && !s->awaiting_job &&
                      !gl_renders_.has_pending(id) && !trace_renders_.has_pending(id) && !s->reader.mid_frame();
    if (config_.idle_timeout.count() > 0 && idle && now - s->last_activity > config_.idle_timeout) {
      log_info(s->name + ": idle for longer than the idle timeout; closing");
      send_error(*s, 0, ErrorCode::TimedOut, 0, "idle for " + std::to_string(config_.idle_timeout.count()) + " ms (idle_timeout); closing");
      s->closing = true;
    }
  }
}

void Server::close_session(Session& s) {
  // Everything the connection had in flight stops and everything it held goes back to the budget.
  for (auto& token : s.jobs) token->request_stop();
  if (s.render_token && s.render_is_trace) s.render_token->request_stop();
  if (gl_renders_.cancel(s.id) || trace_renders_.cancel(s.id)) log_debug(s.name + ": pending render dropped with the connection");
  if (size_t n = meshes_.release_owned_by(s.id)) log_debug(s.name + ": released its " + std::to_string(n) + " mesh(es)");
  loop_->remove(s.token);
  log_debug(s.name + " closed");
}

void Server::close_dead_sessions() {
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    Session& s = *it->second;
    if (!s.dead) update_interest(s);  // a reply or a finished job may have changed what it waits for
    if (!s.dead) {
      ++it;
      continue;
    }
    close_session(s);
    it = sessions_.erase(it);  // closes the socket; its output, memfd frames and inputs are released
  }
  stats_.clients_connected = sessions_.size();
}

}  // namespace envmap::server
