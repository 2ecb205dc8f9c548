// The daemon's lifecycle (server.h): start-up in order, the loop, signals, SIGHUP's reload, the
// shutdown and the watchdog. The parts do the rest.
#include "server/server.h"

#include <string>

#include "common/log.h"
#include "server/signals.h"

namespace envmap::server {

namespace {
constexpr int kTickMs = 500;     // timeouts and the shutdown deadline need no finer grain
constexpr int kMemfdPollMs = 5;  // while a v1 client's render waits for it to read its memfd frames

// Without a service manager hook (tests, KioskDevices{}): every notification goes nowhere.
class NullNotifier : public kiosk::Notifier {
 public:
  void ready() override {}
  void status(std::string_view) override {}
  void watchdog() override {}
  void reloading() override {}
  void stopping() override {}
  std::optional<std::chrono::microseconds> watchdog_interval() const override { return std::nullopt; }
};

}  // namespace

Server::Server(const ServerConfig& config, KioskDevices devices)
    : config_(config), budget_(config.memory_budget), devices_(std::move(devices)) {
  if (config_.max_output_bytes == 0) config_.max_output_bytes = config_.limits.max_frame_bytes;
  if (config_.max_memfd_bytes == 0) config_.max_memfd_bytes = config_.memory_budget / 8;
}

Server::~Server() {
  // Long jobs stop at their next poll; then the work queue goes first (server.h).
  if (work_) work_->cancel_all();
  work_.reset();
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

  transport_ = std::make_unique<Transport>(config_, *loop_, stats_);
  work_ = std::make_unique<WorkQueue>(config_, budget_, *mailbox_, *transport_, stats_);
  kiosk_ = std::make_unique<KioskController>(config_.kiosk, devices_, *loop_, *work_, *notifier_);
  requests_ = std::make_unique<RequestHandler>(config_, budget_, *transport_, *work_, *kiosk_, stats_);

  // GL and the scene before the socket: a client that connects finds a daemon ready to render. The
  // context is made on the GL thread, the one that will use it.
  notifier_->status("creating the GL context");
  const GlWorkerOptions options{.render = config_.render,
                                .scene = config_.scene,
                                .uv_cache_entries = config_.uv_cache_entries,
                                .limits = config_.limits};
  if (Status s = work_->start_gl(options); !s) return Error{"GL: " + s.error().message};
  log_info("renderer: " + work_->gl().describe() +
           (work_->gl().deferred_readback() ? "; pixel-buffer readback (a frame's copy overlaps the next draw)"
                                            : "; direct readback"));
  // The GL layer logged the fallback as a warning; the service's status says it for as long as it runs.
  if (const gl::BackendSelection& selection = work_->gl().backend_selection(); selection.fell_back())
    ready_status_ = "ready; GL backend fallback: asked for " + selection.requested + ", running " +
                    work_->gl().backend_name() + " (" + selection.fallback_reason() + ")";
  log_info("memory budget: " + format_bytes(config_.memory_budget) + " (" + format_bytes(budget_.snapshot().used) +
           " in use)");
  notifier_->status("loading the scene");
  if (Status s = kiosk_->load_configured_scene(); !s) return Error{"scene: " + s.error().message};
  if (!config_.state_directory.empty()) {
    notifier_->status("restoring the saved scene");
    restore_state();
  }
  log_info("scene: environment faces " + std::to_string(config_.scene.face_size) + "x" +
           std::to_string(config_.scene.face_size) + ", atlas gutter " + std::to_string(config_.render.atlas_gutter));

  // Devices before the sockets: a missing GPIO chip or camera fails the start-up, before any client
  // could connect to a daemon that is about to exit.
  if (Status s = kiosk_->start_devices(); !s) return s;
  work_->observe_renders(kiosk_->camera(), [this](bool on) { kiosk_->set_rendering_output(on); });
  // Environment and scene changes, whoever made them (an upload, the camera, SIGHUP), become events.
  work_->observe_scene([this](const protocol::Event& event) { transport_->raise_event(event); });
  notifier_->status("opening the sockets");
  Result<std::vector<kiosk::PassedSocket>> passed = passed_sockets();
  if (!passed) return passed.error();
  if (Status s = transport_->listen(*requests_, std::move(passed.value())); !s) return s;

  // Ready: GL, the scene, the devices and the sockets are all up. The watchdog starts with it, so
  // its first ping comes with READY=1 (start-up may have used part of the interval).
  notifier_->ready();
  notifier_->status(ready_status_);
  watchdog_.emplace(*notifier_);
  if (Status s = watchdog_->start(); !s) return Error{"watchdog: " + s.error().message};
  if (watchdog_->enabled()) {
    if (auto t = loop_->add(watchdog_->fd(), EPOLLIN, [this](uint32_t) { on_watchdog_timer(); }); !t) return t.error();
  }
  return ok_status();
}

Status Server::start_notifier() {
  if (devices_.notifier) notifier_ = devices_.notifier();
  if (!notifier_) notifier_ = std::make_unique<NullNotifier>();
  notifier_->status("starting");
  return ok_status();
}

Result<std::vector<kiosk::PassedSocket>> Server::passed_sockets() {
  if (!devices_.passed_sockets) return std::vector<kiosk::PassedSocket>{};
  return devices_.passed_sockets();
}

int Server::run() {
  for (;;)
    if (std::optional<int> status = step(kTickMs)) return *status;
}

std::optional<int> Server::step(int max_wait_ms) {
  // Workers wake the loop through the mailbox; only a render waiting for a v1 client to read its
  // memfd frames needs polling (the kernel says nothing when a peer reads).
  const bool memfd_waiting = work_->waits_for_memfd_reads();
  Result<int> n = loop_->run_once(memfd_waiting ? std::min(max_wait_ms, kMemfdPollMs) : max_wait_ms);
  if (!n) {
    log_error(n.error().message);
    return 1;
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - last_timer_check_ >= std::chrono::milliseconds(kTickMs)) {
    last_timer_check_ = now;
    transport_->check_timers();
  }
  transport_->close_dead_sessions();
  work_->pump_renders();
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
      // Only the scene and the poses: GPIO, camera, sockets and GL stay as started (a restart
      // applies them).
      kiosk_->apply_settings(std::move(settings.value()));
    }
  }
  // READY=1 follows once the GL thread has reloaded the scene.
  kiosk_->reload_scene([this] {
    notifier_->ready();
    notifier_->status(ready_status_);
  });
}

void Server::begin_shutdown() {
  if (stopping_) return;
  stopping_ = true;
  notifier_->stopping();
  notifier_->status("stopping: finishing in-flight replies");
  requests_->begin_shutdown();
  transport_->raise_event(protocol::Event{.kind = protocol::EventKind::ShuttingDown});
  work_->begin_shutdown();
  stop_deadline_ = std::chrono::steady_clock::now() + config_.shutdown_timeout;
  transport_->stop_listening();
}

bool Server::shutdown_complete() const { return work_->idle() && transport_->all_sent(); }

const kiosk::Pose& Server::kiosk_pose() const { return kiosk_->pose(); }

void Server::on_watchdog_timer() {
  // The loop is alive (it is running this); the workers must be too.
  const bool healthy = work_->workers_progressing(!watchdog_withheld_);
  watchdog_->dispatch(healthy);
  watchdog_withheld_ = !healthy;
}

}  // namespace envmap::server
