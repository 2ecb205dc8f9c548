#include "server/server.h"

#include <fcntl.h>
#include <grp.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "server/kiosk_config.h"
#include "server/log.h"
#include "server/signals.h"

namespace envmap::server {

namespace {
constexpr int kTickMs = 500;        // timeouts and the shutdown deadline need no finer grain
constexpr int kMemfdPollMs = 5;     // while a v1 client's render waits for it to read its memfd frames

MeshTable::Limits mesh_limits(const ServerConfig& c) {
  return MeshTable::Limits{.max_meshes = c.max_meshes,
                           .max_meshes_per_peer = c.max_meshes_per_peer,
                           .max_bytes_per_peer = c.max_mesh_bytes_per_peer ? c.max_mesh_bytes_per_peer : c.memory_budget / 4};
}
}  // namespace

Server::Server(const ServerConfig& config, KioskDevices devices)
    : config_(config), budget_(config.memory_budget), devices_(std::move(devices)), meshes_(mesh_limits(config)) {
  if (config_.max_output_bytes == 0) config_.max_output_bytes = config_.limits.max_frame_bytes;
  if (config_.max_memfd_bytes == 0) config_.max_memfd_bytes = config_.memory_budget / 8;
}

Server::~Server() {
  // Long jobs stop at their next poll; then the GL state goes on the thread its context is current on.
  for (auto& [id, s] : sessions_)
    for (auto& token : s->jobs) token->request_stop();
  if (gl_thread_) gl_thread_->run_and_wait([this] { gl_.reset(); });
}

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
  Result<std::unique_ptr<LoopMailbox>> mailbox = LoopMailbox::create();
  if (!mailbox) return mailbox.error();
  mailbox_ = std::move(mailbox.value());
  if (auto t = loop_->add(mailbox_->fd(), EPOLLIN, [this](uint32_t) { mailbox_->drain(); }); !t) return t.error();
  ignore_sigpipe();
  if (config_.handle_signals) {
    Result<UniqueFd> sfd = open_signal_fd();
    if (!sfd) return sfd.error();
    signals_ = std::move(sfd.value());
    if (auto t = loop_->add(signals_.get(), EPOLLIN, [this](uint32_t) { on_signal(); }); !t) return t.error();
  }

  // GL and the scene before the socket: a client that connects finds a daemon ready to render. The
  // context is made on the GL thread, the one that will use it.
  notifier_->status("creating the GL context");
  gl_thread_ = std::make_unique<JobThread>("envmapd-gl");
  trace_thread_ = std::make_unique<JobThread>("envmapd-trace");
  decode_thread_ = std::make_unique<JobThread>("envmapd-decode");
  Result<std::unique_ptr<GlWorker>> worker = Error{"not created"};
  const GlWorkerOptions options{.render = config_.render, .scene = config_.scene, .uv_cache_entries = config_.uv_cache_entries,
                                .limits = config_.limits};
  gl_thread_->run_and_wait([&] { worker = GlWorker::create(options, budget_); });
  if (!worker) return Error{"GL: " + worker.error().message};
  gl_ = std::move(worker.value());
  log_info("renderer: " + gl_->describe());
  log_info("memory budget: " + format_bytes(config_.memory_budget) + " (" + format_bytes(budget_.snapshot().used) + " in use)");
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
    if (auto t = loop_->add(watchdog_->fd(), EPOLLIN, [this](uint32_t) { on_watchdog_timer(); }); !t) return t.error();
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
  // Workers wake the loop through the mailbox; only a render waiting for a v1 client to read its
  // memfd frames needs polling (the kernel says nothing when a peer reads).
  bool memfd_waiting = false;
  for (const auto& [id, s] : sessions_)
    if (!s->memfd_frames.empty() && s->version < 2 && (gl_renders_.has_pending(id) || trace_renders_.has_pending(id))) memfd_waiting = true;
  Result<int> n = loop_->run_once(memfd_waiting ? std::min(max_wait_ms, kMemfdPollMs) : max_wait_ms);
  if (!n) {
    log_error(n.error().message);
    return 1;
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - last_timer_check_ >= std::chrono::milliseconds(kTickMs)) {
    last_timer_check_ = now;
    check_timers();
  }
  close_dead_sessions();
  pump_renders();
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
  // The scene is the GL thread's: it reloads there, and READY=1 follows once it has.
  const std::optional<protocol::SelectScene> configured = config_.kiosk.scene;
  ++jobs_in_flight_;
  gl_thread_->post([this, configured] {
    Status s = gl_->load_scene(configured);
    mailbox_->post([this, s] {
      --jobs_in_flight_;
      if (!s) log_error("SIGHUP: reloading the configured scene failed, the built-in default is shown: " + s.error().message);
      else log_info("SIGHUP: scene and environment reloaded");
      scene_cycle_ = scene_cycle(config_.kiosk.scene ? config_.kiosk.scene->object : protocol::SceneObject{protocol::UvSphereParams{}});
      scene_index_ = 0;
      notifier_->ready();
      notifier_->status("ready");
    });
  });
}

void Server::begin_shutdown() {
  if (stopping_) return;
  stopping_ = true;
  notifier_->stopping();
  notifier_->status("stopping: finishing in-flight replies");
  // Long jobs (traces, UV buffers, uploads) stop at their next poll and are answered shutting_down;
  // pending traces are answered now. GL renders, a frame each, are finished.
  for (auto& [id, s] : sessions_) {
    for (auto& token : s->jobs) token->request_stop();
    if (s->render_is_trace && s->render_token) s->render_token->request_stop();
  }
  trace_renders_.drain([this](ClientId client, RenderJob job) {
    if (Session* s = find(client))
      send_error(*s, job.request_id, protocol::ErrorCode::ShuttingDown, static_cast<uint16_t>(protocol::MessageType::Render),
                 "the daemon is shutting down");
  });
  stop_deadline_ = std::chrono::steady_clock::now() + config_.shutdown_timeout;
  for (EventLoop::Token t : listener_tokens_) loop_->remove(t);
  listener_tokens_.clear();
  unix_.reset();  // unlinks the socket file: new clients fail to connect instead of hanging
  tcp_.reset();
  passed_.clear();  // the service manager keeps its own copies for the next activation
}

bool Server::shutdown_complete() const {
  if (!gl_renders_.empty() || !trace_renders_.empty() || gl_render_in_flight_ || trace_in_flight_ || jobs_in_flight_ > 0) return false;
  for (const auto& [id, s] : sessions_)
    if (!s->dead && !s->output.empty()) return false;
  return true;
}

bool Server::workers_progressing() {
  const auto now = std::chrono::steady_clock::now();
  for (JobThread* t : {gl_thread_.get(), trace_thread_.get(), decode_thread_.get()}) {
    const auto stalled = t->stalled_for(now);
    if (stalled > config_.hang_timeout) {
      if (!watchdog_withheld_)
        log_error(t->name() + ": one job has made no progress for " +
                  std::to_string(std::chrono::duration_cast<std::chrono::seconds>(stalled).count()) +
                  " s; no longer feeding the watchdog, so the service manager can restart the daemon");
      return false;
    }
  }
  return true;
}

void Server::on_watchdog_timer() {
  // The loop is alive (it is running this); the workers must be too.
  const bool healthy = workers_progressing();
  watchdog_->dispatch(healthy);
  watchdog_withheld_ = !healthy;
}

}  // namespace envmap::server
