#include "server/server.h"

#include <fcntl.h>
#include <grp.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "server/log.h"
#include "server_send.h"
#include "server/signals.h"

namespace envmap::server {

namespace {
constexpr int kTickMs = 500;          // stall checks and the shutdown deadline need no finer grain
constexpr int kReadsPerEvent = 16;    // 1 MiB per client per loop iteration, then others get a turn
}  // namespace

Server::Server(const ServerConfig& config, KioskDevices devices)
    : config_(config), devices_(std::move(devices)), scene_(config.scene), meshes_(config.max_meshes),
      uv_cache_(config.uv_cache_entries) {
  if (config_.max_output_bytes == 0) config_.max_output_bytes = config_.limits.max_frame_bytes;
}

Server::~Server() = default;

Result<std::unique_ptr<Server>> Server::create(const ServerConfig& config, KioskDevices devices) {
  if (auto bad = config.limits.check()) return Error{"limits: " + *bad};
  std::unique_ptr<Server> server(new Server(config, std::move(devices)));
  if (Status s = server->start(); !s) return s.error();
  return server;
}

Status Server::start() {
  if (Status s = start_notifier(); !s) return s;
  Result<EventLoop> loop = EventLoop::create();
  if (!loop) return loop.error();
  loop_.emplace(std::move(loop.value()));
  ignore_sigpipe();
  if (config_.handle_signals) {
    Result<UniqueFd> sfd = open_signal_fd();
    if (!sfd) return sfd.error();
    signals_ = std::move(sfd.value());
    if (auto t = loop_->add(signals_.get(), EPOLLIN, [this](uint32_t) { on_signal(); }); !t) return t.error();
  }

  // GL and the scene before the socket: a client that connects finds a daemon ready to render.
  notifier_->status("creating the GL context");
  Result<std::unique_ptr<RenderService>> r = RenderService::create(config_.render);
  if (!r) return Error{"GL: " + r.error().message};
  renderer_ = std::move(r.value());
  log_info("renderer: " + renderer_->describe());
  notifier_->status("loading the scene");
  if (Status s = load_configured_scene(); !s) return Error{"scene: " + s.error().message};
  log_info("scene: environment faces " + std::to_string(config_.scene.face_size) + "x" + std::to_string(config_.scene.face_size) +
           ", atlas gutter " + std::to_string(config_.render.atlas_gutter));

  // Devices before the sockets: a missing GPIO chip or camera fails the start-up, before any client
  // could connect to a daemon that is about to exit.
  if (Status s = start_devices(); !s) return s;
  notifier_->status("opening the sockets");
  if (Status s = start_listeners(); !s) return s;

  // Ready: GL, the scene, the devices and the sockets are all up. The watchdog starts with it, so
  // its first ping comes with READY=1 (start-up may have used part of the interval).
  notifier_->ready();
  notifier_->status("ready");
  watchdog_.emplace(*notifier_);
  if (Status s = watchdog_->start(); !s) return Error{"watchdog: " + s.error().message};
  if (watchdog_->enabled()) {
    if (auto t = loop_->add(watchdog_->fd(), EPOLLIN, [this](uint32_t) { watchdog_->dispatch(); }); !t) return t.error();
  }
  return ok_status();
}

Status Server::start_listeners() {
  std::vector<kiosk::PassedSocket> passed;
  if (devices_.passed_sockets) {
    Result<std::vector<kiosk::PassedSocket>> p = devices_.passed_sockets();
    if (!p) return p.error();
    passed = std::move(p.value());
  }
  if (!passed.empty()) return take_passed_sockets(std::move(passed));
  return bind_own_sockets();
}

Status Server::add_listener(int fd) {
  Result<EventLoop::Token> t = loop_->add(fd, EPOLLIN, [this, fd](uint32_t) { on_accept(fd); });
  if (!t) return t.error();
  listener_tokens_.push_back(t.value());
  return ok_status();
}

Status Server::take_passed_sockets(std::vector<kiosk::PassedSocket> passed) {
  // Owned from here on, also the ones refused below (closed with `owned`).
  std::vector<UniqueFd> owned;
  for (const kiosk::PassedSocket& p : passed) owned.emplace_back(p.fd);
  for (size_t i = 0; i < passed.size(); ++i) {
    const kiosk::PassedSocket& p = passed[i];
    const bool usable = p.listening && (p.family == AF_UNIX || p.family == AF_INET || p.family == AF_INET6);
    if (!usable) {
      log_warning("ignoring passed socket " + std::to_string(p.fd) + " (" + p.name + "): not a listening Unix or TCP stream socket");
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
      if (::getsockname(p.fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0 && socket_path_.empty()) socket_path_ = addr.sun_path;
      log_info("listening on passed socket " + std::string(addr.sun_path) + " (" + p.name + ")");
    } else {
      Result<uint16_t> port = bound_port(p.fd);
      if (port && !tcp_port_) tcp_port_ = port.value();
      log_info("listening on passed tcp socket, port " + std::to_string(port ? port.value() : 0) + " (" + p.name + ")");
    }
    passed_.push_back(std::move(owned[i]));
  }
  if (passed_.empty()) return Error{"socket activation: none of the " + std::to_string(passed.size()) + " passed sockets is usable"};
  return ok_status();
}

Status Server::bind_own_sockets() {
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

int Server::run() {
  for (;;)
    if (std::optional<int> status = step(kTickMs)) return *status;
}

std::optional<int> Server::step(int max_wait_ms) {
  // Pending renders: poll, so a frame follows as soon as I/O is handled; else sleep until a tick.
  const int timeout = scheduler_.empty() ? max_wait_ms : 0;
  Result<int> n = loop_->run_once(timeout);
  if (!n) {
    log_error(n.error().message);
    return 1;
  }
  if (!scheduler_.empty()) {
    on_render_begin();
    run_one_render();
    on_render_end();
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - last_stall_check_ >= std::chrono::milliseconds(kTickMs)) {
    last_stall_check_ = now;
    check_stalls();
  }
  close_dead_sessions();
  if (stopping_ && (shutdown_complete() || now >= stop_deadline_)) {
    if (!shutdown_complete()) log_warning("shutdown: timed out waiting for clients to read their replies");
    log_info("stopped");
    return 0;
  }
  return std::nullopt;
}

void Server::request_stop() { begin_shutdown(); }
void Server::request_reload() { reload(); }

void Server::on_signal() {
  while (int sig = read_signal(signals_.get())) {
    if (sig == SIGHUP) {
      reload();
    } else {
      log_info(std::string("received ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") + ": shutting down");
      begin_shutdown();
    }
  }
}

void Server::reload() {
  notifier_->reloading();
  notifier_->status("reloading the configuration");
  if (config_.reread_settings) {
    Result<KioskSettings> settings = config_.reread_settings();
    if (!settings) {
      log_error("SIGHUP: the configuration has errors, keeping the old one:\n" + settings.error().message);
    } else {
      // Only what a running daemon can change: the scene and the poses. GPIO, camera, sockets and GL
      // stay as started (a restart applies them).
      KioskSettings& k = settings.value();
      config_.kiosk.scene = std::move(k.scene);
      config_.kiosk.default_pose = k.default_pose;
      config_.kiosk.presets = std::move(k.presets);
      pose_index_ = 0;
    }
  }
  if (Status s = load_configured_scene(); !s) {
    log_error("SIGHUP: reloading the scene failed, keeping the old one: " + s.error().message);
  } else {
    uv_cache_.clear();
    log_info("SIGHUP: scene and environment reloaded");
  }
  notifier_->ready();
  notifier_->status("ready");
}

void Server::begin_shutdown() {
  if (stopping_) return;
  stopping_ = true;
  notifier_->stopping();
  notifier_->status("stopping: finishing in-flight replies");
  stop_deadline_ = std::chrono::steady_clock::now() + config_.shutdown_timeout;
  for (EventLoop::Token t : listener_tokens_) loop_->remove(t);
  listener_tokens_.clear();
  unix_.reset();  // unlinks the socket file: new clients fail to connect instead of hanging
  tcp_.reset();
  passed_.clear();  // the service manager keeps its own copies for the next activation
}

bool Server::shutdown_complete() const {
  if (!scheduler_.empty()) return false;
  for (const auto& [id, s] : sessions_)
    if (!s->dead && !s->output.empty()) return false;
  return true;
}

void Server::on_accept(int listen_fd) {
  for (int i = 0; i < 16; ++i) {  // a burst of connections, but not forever
    Result<UniqueFd> fd = accept_connection(listen_fd);
    if (!fd) {
      log_warning(fd.error().message);  // EMFILE and friends: the daemon goes on
      return;
    }
    if (!fd->valid()) return;
    if (sessions_.size() >= config_.max_clients) {
      log_warning("refusing a connection: " + std::to_string(sessions_.size()) + " clients already (--max-clients)");
      continue;  // closed by its destructor
    }
    const ClientId id = next_client_++;
    const bool unix_socket = is_unix_socket(fd->get());
    auto session = std::make_unique<Session>(id, std::move(fd.value()), unix_socket, config_.limits, config_.max_output_bytes);
    session->name = "client " + std::to_string(id);
    Session* raw = session.get();
    Result<EventLoop::Token> t = loop_->add(raw->socket.get(), EPOLLIN, [this, raw](uint32_t ev) { on_session_event(*raw, ev); });
    if (!t) {
      log_warning(t.error().message);
      continue;
    }
    raw->token = t.value();
    raw->interest = EPOLLIN;
    sessions_.emplace(id, std::move(session));
    ++stats_.clients_total;
    log_debug(raw->name + " connected");
  }
}

Session* Server::find(ClientId id) {
  auto it = sessions_.find(id);
  return it == sessions_.end() || it->second->dead ? nullptr : it->second.get();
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

void Server::read_requests(Session& s) {
  for (int i = 0; i < kReadsPerEvent && !s.dead && !s.closing; ++i) {
    if (s.output.bytes_queued() > config_.read_pause_bytes) return;  // backpressure: read later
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
    s.reader.feed(std::span<const uint8_t>(read_scratch_.data(), r.bytes));
    for (;;) {
      protocol::ReadStep step = s.reader.next();
      if (auto* frame = std::get_if<protocol::Frame>(&step)) {
        handle_frame(s, *frame);
        if (s.dead || s.closing) return;
      } else if (auto* err = std::get_if<protocol::FramingError>(&step)) {
        ++stats_.framing_errors;
        log_info(s.name + ": framing error, closing: " + err->detail);
        send(s, protocol::make_error_reply(*err, config_.limits), 0);
        s.closing = true;
        return;
      } else {
        break;
      }
    }
  }
}

void Server::flush(Session& s) {
  if (s.dead || s.output.empty()) return;
  const uint64_t before = s.output.bytes_sent();
  int err = 0;
  const OutputQueue::Flush f = s.output.flush(s.socket.get(), &err);
  stats_.bytes_sent += s.output.bytes_sent() - before;
  if (s.output.bytes_sent() != before) s.last_progress = std::chrono::steady_clock::now();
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
  if (!s.closing && s.output.bytes_queued() <= config_.read_pause_bytes) want |= EPOLLIN;
  if (!s.output.empty()) {
    want |= EPOLLOUT;
    // A fresh wait for the peer starts now (stall detection measures progress from here).
    if (!(s.interest & EPOLLOUT)) s.last_progress = std::chrono::steady_clock::now();
  }
  if (want == s.interest) return;
  if (Status st = loop_->modify(s.token, want); !st) {
    log_warning(s.name + ": " + st.error().message);
    s.dead = true;
    return;
  }
  s.interest = want;
}

void Server::check_stalls() {
  const auto now = std::chrono::steady_clock::now();
  for (auto& [id, s] : sessions_) {
    if (s->dead || s->output.empty()) continue;
    if (now - s->last_progress > config_.stall_timeout) {
      log_warning(s->name + ": " + std::to_string(s->output.bytes_queued()) + " bytes unread for longer than the stall timeout; disconnecting");
      s->dead = true;
    }
  }
}

void Server::close_dead_sessions() {
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    Session& s = *it->second;
    if (!s.dead) update_interest(s);  // the render or a reply may have changed what it waits for
    if (!s.dead) {
      ++it;
      continue;
    }
    if (scheduler_.cancel(s.id)) log_debug(s.name + ": pending render dropped with the connection");
    loop_->remove(s.token);
    log_debug(s.name + " closed");
    it = sessions_.erase(it);  // closes the socket
  }
  stats_.clients_connected = sessions_.size();
}

}  // namespace envmap::server
