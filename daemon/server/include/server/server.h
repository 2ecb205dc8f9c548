// The daemon: listeners and sessions on one event loop thread, the heavy work on job threads (the
// thread model: docs/DESIGN.md §3, "Threads"), one memory budget over all of it. Server is its lifecycle (start-up, the loop, signals,
// reload, shutdown, the service manager); the rest is in parts with one concern each, every one of
// them usable without the others' GL:
//   Transport        (transport.h)         listeners, connections and their limits, framing, output,
//                                           the hello, idle and stall timers, queuing replies;
//   RequestHandler   (request_handler.h)   what each request does, admission by limits and budget,
//                                           the uploaded meshes; the transport's RequestSink;
//   WorkQueue        (work_queue.h)        the GL, UV, trace and decode threads, the GL thread's state,
//                                           the order of a connection's jobs, render scheduling;
//   KioskController  (kiosk_controller.h)  GPIO, the camera, the scene cycle and the kiosk pose;
//   MemoryBudget     (memory_budget.h)     the one budget every part reserves from.
// Each part's header states the policies it implements (each documented in envmapd --help and in
// SPEC.md §10). In short: the event loop does I/O, framing, the cheap requests and scheduling, and
// everything else is a job on a worker thread (work_queue.h); every request's memory is reserved
// before its work (request_handler.h); connections have limits, timeouts and backpressure, and a
// connection is never closed without an error frame (transport.h); the kiosk's devices exist only
// for the configuration's sections (kiosk_controller.h).
//
// Lifecycle policies, implemented here:
//  * SIGTERM/SIGINT: stop accepting, answer new requests with shutting_down, cancel long jobs, finish
//    pending GL renders and send what is queued (at most shutdown_timeout), exit 0. SIGHUP: re-read
//    the configuration's scene and poses, reload the scene and environment, empty the UV cache.
//  * Service manager (kiosk::Notifier): STATUS= lines during start-up, READY=1 once GL, the scene,
//    the devices and the sockets are up; WATCHDOG=1 from this loop at half WatchdogSec, but only while
//    every worker makes progress (a job stuck longer than hang_timeout, such as a hung GL call, stops
//    the pings so systemd restarts the service); RELOADING=1 ... READY=1 around SIGHUP; STOPPING=1.
//  * Start-up order: GL and the scene (the configured one, then the saved state over it when
//    --state-dir is set: state_store.h), then the devices, then the sockets: a client that connects
//    finds a daemon ready to render, and a missing device fails the start before any client could
//    connect. A saved state that cannot be restored is logged and the configured scene shown.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/event_loop.h"
#include "geometry/image.h"
#include "kiosk/camera_face_feeder.h"
#include "kiosk/gpio_controller.h"
#include "kiosk/watchdog_pinger.h"
#include "protocol/messages.h"
#include "server/config.h"
#include "server/gl_worker.h"
#include "server/job_thread.h"
#include "server/kiosk_controller.h"
#include "server/kiosk_devices.h"
#include "server/listener.h"
#include "server/memory_budget.h"
#include "server/mesh_table.h"
#include "server/render_scheduler.h"
#include "server/request_handler.h"
#include "server/session.h"
#include "server/state_store.h"
#include "server/transport.h"
#include "server/work_queue.h"

namespace envmap::server {

class Server {
 public:
  // Binds the listeners (or takes the passed ones), creates the GL context, loads the scene and
  // starts the configured devices; any failure is returned, naming what failed.
  static Result<std::unique_ptr<Server>> create(const ServerConfig& config, KioskDevices devices = {});
  ~Server();

  // Runs until SIGTERM/SIGINT (or request_stop()); returns the exit status (0 after a clean stop).
  int run();
  // One loop iteration, waiting at most max_wait_ms for I/O: what run() repeats, for tests that
  // drive the daemon and its fakes from one thread. Returns the exit status once the daemon stopped.
  std::optional<int> step(int max_wait_ms);
  // Starts the shutdown as SIGTERM does (from a handler on the loop's thread).
  void request_stop();
  // As SIGHUP does.
  void request_reload();
  const std::string& socket_path() const { return transport_->socket_path(); }
  std::optional<uint16_t> tcp_port() const { return transport_->tcp_port(); }
  // The pose a render asking for the configured default pose gets now.
  const kiosk::Pose& kiosk_pose() const;
  uint64_t environment_generation() const { return work_->gl().environment_generation(); }
  // Environment uploads to the renderer: whole ones, and faces in all (a camera frame feeding one
  // face costs one). In version 3's stats list (environment_full_uploads, environment_face_uploads);
  // versions 1 and 2 have no place for them.
  uint64_t environment_full_uploads() const { return work_->gl().counters().environment_full_uploads; }
  uint64_t environment_face_uploads() const { return work_->gl().counters().environment_face_uploads; }
  // Jobs posted and not yet answered (tests wait for them to settle).
  size_t jobs_in_flight() const { return work_->jobs_in_flight(); }

 private:
  Server(const ServerConfig& config, KioskDevices devices);
  Status start();
  Status start_notifier();
  Result<std::vector<kiosk::PassedSocket>> passed_sockets();

  // Signals and lifecycle (server.cpp).
  void on_signal();
  void reload();
  void begin_shutdown();
  bool shutdown_complete() const;
  void on_watchdog_timer();
  // Start-up (state_restore.cpp): the saved state over the configured scene, then the writer.
  void restore_state();

  // Declared first, destroyed last: everything below may hold a Reservation of it.
  ServerConfig config_;
  MemoryBudget budget_;
  KioskDevices devices_;
  protocol::StatsReply stats_;  // the daemon's counters: each part adds to them
  std::unique_ptr<kiosk::Notifier> notifier_;
  std::unique_ptr<LoopMailbox> mailbox_;
  std::optional<EventLoop> loop_;
  UniqueFd signals_;
  std::optional<kiosk::WatchdogPinger> watchdog_;
  bool watchdog_withheld_ = false;

  bool stopping_ = false;
  // STATUS= once up: "ready", and what the GL backend fell back from when it did (gl/context.h).
  std::string ready_status_ = "ready";
  std::chrono::steady_clock::time_point stop_deadline_;
  std::chrono::steady_clock::time_point last_timer_check_ = std::chrono::steady_clock::now();

  // The parts, destroyed in reverse: first the work queue (its threads are joined, and the GlWorker
  // destroyed on its own thread, after the destructor has cancelled every long job), so no job runs
  // while the kiosk's camera, the meshes or the sessions it may touch go away; then the kiosk
  // controller, the request handler (the meshes) and last the transport (the sessions, their output
  // and their reservations). The mailbox and the loop above outlive them all: results posted and
  // never run are dropped with the mailbox.
  // The saved state: destroyed after every part that records into it (its destructor writes what is
  // pending), before the budget its reservations belong to.
  std::unique_ptr<StateStore> state_;
  std::unique_ptr<Transport> transport_;
  std::unique_ptr<RequestHandler> requests_;
  std::unique_ptr<KioskController> kiosk_;
  std::unique_ptr<WorkQueue> work_;
};

}  // namespace envmap::server
