// The transport (transport.h): listeners, accepting (with the connection limits), reading and
// framing (with the per-type body limits, checked from each header), writing, the per-connection
// timers (hello deadline, idle timeout, stalled output) and queuing replies. Event-loop thread only.
#include "server/transport.h"

#include <fcntl.h>
#include <grp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>

#include "common/log.h"
#include "common/socket_io.h"
#include "protocol/body_limits.h"
#include "protocol/codec.h"

namespace envmap::server {

using protocol::ErrorCode;
using Clock = std::chrono::steady_clock;

namespace {
constexpr int kReadsPerEvent = 16;  // 1 MiB per client per loop iteration, then others get a turn
constexpr int kAcceptsPerEvent = 16;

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

Transport::Transport(const ServerConfig& config, EventLoop& loop, protocol::StatsReply& stats)
    : config_(config), loop_(loop), stats_(stats) {}

Status Transport::listen(RequestSink& sink, std::vector<kiosk::PassedSocket> passed) {
  sink_ = &sink;
  if (!passed.empty()) return take_passed_sockets(std::move(passed));
  return bind_own_sockets();
}

void Transport::stop_listening() {
  for (EventLoop::Token t : listener_tokens_) loop_.remove(t);
  listener_tokens_.clear();
  unix_.reset();  // unlinks the socket file: new clients fail to connect instead of hanging
  tcp_.reset();
  passed_.clear();  // the service manager keeps its own copies for the next activation
}

Status Transport::add_listener(int fd) {
  Result<EventLoop::Token> t = loop_.add(fd, EPOLLIN, [this, fd](uint32_t) { on_accept(fd); });
  if (!t) return t.error();
  listener_tokens_.push_back(t.value());
  return ok_status();
}

Status Transport::take_passed_sockets(std::vector<kiosk::PassedSocket> passed) {
  // Owned from here on, also the ones refused below (closed with `owned`).
  std::vector<UniqueFd> owned;
  for (const kiosk::PassedSocket& p : passed) owned.emplace_back(p.fd);
  // The fd's name as the service manager gave it (FileDescriptorName=, the unit's name by default);
  // sd_listen_fds_with_names says "unknown" when none was given (systemd-socket-activate, say).
  const auto named = [](const kiosk::PassedSocket& p) {
    return p.name.empty() || p.name == "unknown" ? std::string() : " (" + p.name + ")";
  };
  for (size_t i = 0; i < passed.size(); ++i) {
    const kiosk::PassedSocket& p = passed[i];
    const bool usable = p.listening && (p.family == AF_UNIX || p.family == AF_INET || p.family == AF_INET6);
    if (!usable) {
      log_warning("ignoring passed socket " + std::to_string(p.fd) + named(p) +
                  ": not a listening Unix or TCP stream socket");
      continue;
    }
    // accept_connection loops until EAGAIN: the listening socket itself must not block.
    const int flags = ::fcntl(p.fd, F_GETFL);
    if (flags < 0 || ::fcntl(p.fd, F_SETFL, flags | O_NONBLOCK) != 0)
      return Error{"passed socket " + std::to_string(p.fd) + ": O_NONBLOCK: " + std::strerror(errno)};
    if (Status s = add_listener(p.fd); !s) return s;
    if (p.family == AF_UNIX) {
      sockaddr_un addr{};
      socklen_t len = sizeof addr;
      if (::getsockname(p.fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0 && socket_path_.empty())
        socket_path_ = addr.sun_path;
      log_info("listening on passed socket " + std::string(addr.sun_path) + named(p));
    } else {
      Result<uint16_t> port = bound_port(p.fd);
      if (port && !tcp_port_) tcp_port_ = port.value();
      log_info("listening on passed tcp socket, port " + std::to_string(port ? port.value() : 0) + named(p));
    }
    passed_.push_back(std::move(owned[i]));
  }
  if (passed_.empty())
    return Error{"socket activation: none of the " + std::to_string(passed.size()) + " passed sockets is usable"};
  return ok_status();
}

Status Transport::bind_own_sockets() {
  UnixListenOptions uo;
  uo.path = config_.socket_path.empty() ? default_socket_path() : config_.socket_path;
  uo.mode = static_cast<mode_t>(config_.socket_mode);
  Result<UnixListener> ul = UnixListener::listen(uo);
  if (!ul) return ul.error();
  unix_.emplace(std::move(ul.value()));
  socket_path_ = unix_->path();
  if (!config_.socket_group.empty()) {
    // The group clients belong to ([sockets] group); under systemd the socket unit sets it instead.
    const group* g = ::getgrnam(config_.socket_group.c_str());
    if (!g) return Error{"[sockets] group \"" + config_.socket_group + "\": no such group"};
    if (::chown(socket_path_.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0)
      return Error{"chgrp " + config_.socket_group + " " + socket_path_ + ": " + std::strerror(errno)};
  }
  if (Status s = add_listener(unix_->fd()); !s) return s;
  log_info("listening on " + unix_->path());

  if (config_.tcp) {
    Result<TcpListenOptions> to = parse_tcp_address(*config_.tcp);
    if (!to) return to.error();
    to->allow_non_loopback = config_.tcp_allow_remote;
    Result<UniqueFd> tl = listen_tcp(to.value());
    if (!tl) return tl.error();
    tcp_ = std::move(tl.value());
    if (Result<uint16_t> p = bound_port(tcp_.get())) tcp_port_ = p.value();
    if (Status s = add_listener(tcp_.get()); !s) return s;
    log_info("listening on tcp " + to->host + ":" + std::to_string(tcp_port_.value_or(0)));
  }
  return ok_status();
}

bool Transport::all_sent() const {
  for (const auto& [id, s] : sessions_)
    if (!s->dead && !s->output.empty()) return false;
  return true;
}

Session* Transport::find(ClientId id) {
  auto it = sessions_.find(id);
  return it == sessions_.end() || it->second->dead ? nullptr : it->second.get();
}

size_t Transport::connections_of(const PeerKey& peer) const {
  size_t n = 0;
  for (const auto& [id, s] : sessions_)
    if (!s->dead && !s->evicted && s->peer == peer) ++n;
  return n;
}

bool Transport::evict_silent_connection(const PeerKey& peer) {
  Session* oldest = nullptr;
  bool oldest_has_input = true;
  for (auto& [id, s] : sessions_) {
    if (s->dead || s->evicted || s->hello_done || !(s->peer == peer)) continue;
    // One whose hello may be waiting unread is spared while a silent one is there.
    int unread = 0;
    const bool has_input = ::ioctl(s->socket.get(), FIONREAD, &unread) == 0 && unread > 0;
    if (!oldest || (oldest_has_input && !has_input) ||
        (has_input == oldest_has_input && s->connected_at < oldest->connected_at)) {
      oldest = s.get();
      oldest_has_input = has_input;
    }
  }
  if (!oldest) return false;
  log_info(oldest->name + ": closed without hello to make room for a new connection of " + describe(peer));
  send_error(*oldest, 0, ErrorCode::Busy, 0,
             describe(peer) + " is at max_connections_per_peer: the oldest connection without hello is closed");
  oldest->closing = true;
  oldest->evicted = true;
  return true;
}

void Transport::refuse_connection(UniqueFd fd, const std::string& why) {
  // A client that is turned away learns why: one error frame (request id 0), written straight into
  // the fresh socket's empty buffer, then the connection is closed.
  log_warning("refusing a connection: " + why);
  const std::vector<uint8_t> bytes =
      protocol::encode(protocol::make_error_reply(protocol::MessageError{ErrorCode::Busy, why}, 0, config_.limits), 0);
  (void)write_with_fd(fd.get(), bytes);
  ::shutdown(fd.get(), SHUT_WR);
}

void Transport::on_accept(int listen_fd) {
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
      refuse_connection(std::move(fd.value()),
                        std::to_string(sessions_.size()) + " clients connected already (max_clients); retry later");
      continue;
    }
    if (connections_of(peer) >= config_.max_connections_per_peer && !evict_silent_connection(peer)) {
      refuse_connection(std::move(fd.value()), describe(peer) + " has " +
                                                   std::to_string(config_.max_connections_per_peer) +
                                                   " connections that said hello already (max_connections_per_peer)");
      continue;
    }
    const ClientId id = next_client_++;
    auto session = std::make_unique<Session>(id, std::move(fd.value()), unix_socket, peer, config_.limits,
                                             config_.max_output_bytes);
    session->name = "client " + std::to_string(id);
    Session* raw = session.get();
    raw->reader.set_body_policy([this, raw](const protocol::FrameHeader& h) { return admit_body(*raw, h); });
    Result<EventLoop::Token> t =
        loop_.add(raw->socket.get(), EPOLLIN, [this, raw](uint32_t ev) { on_session_event(*raw, ev); });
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

std::optional<protocol::MessageError> Transport::admit_body(Session& s, const protocol::FrameHeader& h) {
  // Called by the framer as soon as a header is complete: a body that this type cannot have, or
  // that the sink cannot take (the budget), is refused now and discarded as it arrives, never stored. The
  // client hears it at once, not after it has sent the whole body (the framer's RefusedFrame, which
  // comes once the body has been read past, is then only counted: handle_buffered).
  std::optional<protocol::MessageError> refused = body_refusal(s, h);
  if (refused) send_error(s, h.request_id, h.type, *refused);
  return refused;
}

std::optional<protocol::MessageError> Transport::body_refusal(Session& s, const protocol::FrameHeader& h) {
  const std::optional<uint64_t> ceiling = protocol::max_request_body_bytes(h.type, config_.limits);
  if (!ceiling) {
    // Unknown or reply types: small bodies go to the decoder, which names the problem exactly.
    if (h.body_length <= 4096) return std::nullopt;
    const bool known = protocol::is_known_message_type(h.type);
    return protocol::MessageError{known ? ErrorCode::WrongDirection : ErrorCode::UnknownMessageType,
                                  "message type " + std::to_string(h.type) + " with a " +
                                      std::to_string(h.body_length) +
                                      "-byte body: not a request the daemon takes; body discarded"};
  }
  if (h.body_length > *ceiling)
    return protocol::MessageError{ErrorCode::LimitExceeded, std::string(protocol::message_type_name(h.message_type())) +
                                                                " body of " + std::to_string(h.body_length) +
                                                                " bytes: this type has at most " +
                                                                std::to_string(*ceiling) + "; body discarded"};
  const auto type = h.message_type();
  if (type != protocol::MessageType::UploadMesh && type != protocol::MessageType::UploadEnvironment)
    return std::nullopt;
  // An upload's body is large by nature: whether it may come now (memory, mesh slots) is the sink's.
  return sink_->admit_upload(s, h);
}

void Transport::on_session_event(Session& s, uint32_t events) {
  if (s.dead) return;
  if (events & EPOLLOUT) flush(s);
  if ((events & (EPOLLIN | EPOLLHUP | EPOLLRDHUP)) && !s.dead) read_requests(s);
  if ((events & EPOLLERR) && !s.dead) {
    log_debug(s.name + ": socket error");
    s.dead = true;
  }
  if (!s.dead) update_interest(s);
}

bool Transport::reading_paused(const Session& s) const {
  // Backpressure on a client that does not read its replies, and on one whose requests wait for its
  // job: it may finish sending a frame, but whole frames are not piled up behind the job.
  return s.output.bytes_queued() > config_.read_pause_bytes || (s.awaiting_job && s.reader.frames_ready() > 0);
}

void Transport::read_requests(Session& s) {
  for (int i = 0; i < kReadsPerEvent && !s.dead && !s.closing; ++i) {
    if (reading_paused(s)) return;
    std::vector<UniqueFd> fds;
    const ReadResult r = read_with_fds(s.socket.get(), read_scratch_, fds);
    // No request of this protocol carries a descriptor: whatever arrived is closed right here.
    if (!fds.empty()) log_debug(s.name + ": closed " + std::to_string(fds.size()) + " unexpected file descriptor(s)");
    if (r.status == IoStatus::WouldBlock) return;
    if (r.status != IoStatus::Ok) {
      if (s.reader.mid_frame())
        log_info(s.name + " disconnected in the middle of a message");
      else
        log_debug(s.name + " disconnected");
      s.dead = true;
      return;
    }
    stats_.bytes_received += r.bytes;
    s.last_activity = Clock::now();
    s.reader.feed(std::span<const uint8_t>(read_scratch_.data(), r.bytes));
    handle_buffered(s);
  }
}

void Transport::handle_buffered(Session& s) {
  while (!s.dead && !s.closing && !s.awaiting_job) {
    protocol::ReadStep step = s.reader.next();
    if (auto* frame = std::get_if<protocol::Frame>(&step)) {
      ++stats_.requests_total;
      sink_->on_frame(s, *frame);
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

void Transport::flush(Session& s) {
  if (s.dead || s.output.empty()) return;
  const uint64_t before = s.output.bytes_sent();
  int err = 0;
  const OutputQueue::Flush f = s.output.flush(s.socket.get(), &err);
  stats_.bytes_sent += s.output.bytes_sent() - before;
  if (s.output.bytes_sent() != before) s.last_progress = s.last_activity = Clock::now();
  if (f == OutputQueue::Flush::Closed || f == OutputQueue::Flush::Error) {
    if (f == OutputQueue::Flush::Error) log_info(s.name + ": write failed: " + std::strerror(err));
    s.dead = true;
    return;
  }
  if (f == OutputQueue::Flush::Drained) deliver_events(s);
}

void Transport::raise_event(const protocol::Event& event) {
  const uint32_t bit = protocol::event_bit(event.kind);
  for (auto& [id, s] : sessions_) {
    if (s->dead || !(s->event_mask & bit)) continue;
    s->pending_events.merge(event);
    deliver_events(*s);
  }
}

void Transport::deliver_events(Session& s) {
  if (s.dead || s.pending_events.empty() || !s.output.empty()) return;
  for (const protocol::Event& event : s.pending_events.take()) {
    std::vector<uint8_t> bytes = protocol::encode(event, 0);
    if (!s.output.push(std::move(bytes))) break;  // only a max_output_bytes below one event: drop
  }
  flush(s);
}

void Transport::update_interest(Session& s) {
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
  if (Status st = loop_.modify(s.token, want); !st) {
    log_warning(s.name + ": " + st.error().message);
    s.dead = true;
    return;
  }
  s.interest = want;
}

void Transport::check_timers() {
  const auto now = Clock::now();
  for (auto& [id, s] : sessions_) {
    if (s->dead || s->closing) continue;
    if (!s->output.empty() && now - s->last_progress > config_.stall_timeout) {
      log_warning(s->name + ": " + std::to_string(s->output.bytes_queued()) +
                  " bytes unread for longer than the stall timeout; disconnecting");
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
    const bool idle = s->hello_done && s->output.empty() && s->jobs.empty() && s->renders_in_flight == 0 &&
                      !s->awaiting_job && !sink_->has_pending_work(*s) && !s->reader.mid_frame();
    if (config_.idle_timeout.count() > 0 && idle && now - s->last_activity > config_.idle_timeout) {
      log_info(s->name + ": idle for longer than the idle timeout; closing");
      send_error(*s, 0, ErrorCode::TimedOut, 0,
                 "idle for " + std::to_string(config_.idle_timeout.count()) + " ms (idle_timeout); closing");
      s->closing = true;
    }
  }
}

void Transport::close_session(Session& s) {
  // Everything the connection had in flight stops and everything it held goes back to the budget.
  sink_->on_session_closed(s);
  loop_.remove(s.token);
  log_debug(s.name + " closed");
}

void Transport::close_dead_sessions() {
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

void Transport::send_error(Session& s, uint64_t request_id, uint16_t failed_type, const protocol::MessageError& error) {
  send_error(s, request_id, error.code, failed_type, error.detail);
}

void Transport::send_error(Session& s, uint64_t request_id, ErrorCode code, uint16_t failed_type, std::string detail) {
  if (s.dead) return;
  ++stats_.message_errors;
  log_debug(s.name + ": " + std::string(protocol::error_code_name(code)) + ": " + detail);
  const protocol::MessageError error{for_version(code, s.version), std::move(detail)};
  // Small, and a connection is never dropped without one: error frames bypass the output bound.
  s.output.push_unbounded(protocol::encode(protocol::make_error_reply(error, failed_type, config_.limits), request_id));
  flush(s);
}

void Transport::queue_reply(Session& s, uint64_t request_id, uint16_t type, JobOutcome outcome) {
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
                std::to_string(s.output.bytes_queued()) + " of " + std::to_string(s.output.max_bytes()) +
                " bytes unsent)");
    return send_error(
        s, request_id, ErrorCode::LimitExceeded, type,
        "the reply (" + std::to_string(size) + " bytes) does not fit this connection's output bound (" +
            std::to_string(s.output.max_bytes() - std::min(s.output.max_bytes(), s.output.bytes_queued())) +
            " bytes free; max_output_bytes): read the replies already sent");
  }
  if (memfd)
    s.memfd_frames.push_back(
        Session::MemfdFrame{outcome.frame_sequence, s.output.bytes_pushed(), std::move(memfd_memory)});
  flush(s);
}

}  // namespace envmap::server
