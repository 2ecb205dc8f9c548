// The daemon: listeners and sessions on one event loop thread, the heavy work on three worker
// threads, one memory budget over all of it.
//
// Threads (job_thread.h). The event loop thread does I/O, framing, the cheap requests (hello, ping,
// get_stats, get_resources, release_mesh, keep_mesh, release_frame), admission (limits and budget
// estimates) and scheduling. Everything else is a job:
//   GL thread      owns the GL context and the scene (GlWorker): GL renders, get_uvs, select_scene,
//                  applying an environment, camera frames, reloads;
//   trace thread   raytrace renders, on a snapshot of the scene (trace_job.h);
//   decode thread  uploads: parsing and validating a mesh, decoding PNG faces.
// A job's result comes back through the LoopMailbox already encoded; the loop only queues it. Long
// jobs poll a CancelToken: a disconnect, a newer render of the same connection (for a trace) and
// SIGTERM stop them within milliseconds.
//
// Policies (each documented in envmapd --help and in SPEC.md §10):
//  * Requests of a connection take effect in the order they arrive: while its upload, select_scene
//    or get_uvs is in flight the connection's later requests wait. Replies to renders may come after
//    replies to later cheap requests (match them by request id).
//  * Renders: one pending and one in flight per connection; a newer one supersedes the pending one
//    (error superseded to the old id) and cancels an in-flight trace. Clients are served round-robin,
//    one GL render and one trace at a time.
//  * Budget: every request's memory is estimated and reserved before the work (work_estimates.h);
//    what does not fit is answered over_budget (busy on a version 1 connection) and nothing else is
//    disturbed. Only uploads may carry large bodies; other types are refused from their header and
//    their bodies are discarded unread into memory.
//  * Connections: max_clients in all and max_connections_per_peer per uid; past either a new
//    connection gets one busy error and is closed. No hello within hello_timeout: an error, closed.
//    idle_timeout (when set): an error, closed. Meshes belong to their uploader's connection.
//  * Backpressure: while more than read_pause_bytes of a client's replies are unsent its requests are
//    not read; its renders wait until at most render_ready_bytes are unsent, and while it has
//    max_memfd_frames memfd frames (or max_memfd_bytes) in flight. A reply that does not fit
//    max_output_bytes is replaced by a limit_exceeded error; output that makes no progress for
//    stall_timeout disconnects that client only.
//  * A message error gets an error reply and the connection stays usable; a framing error gets an
//    error (request id 0) and the connection is closed once it has been sent.
//  * SIGTERM/SIGINT: stop accepting, answer new requests with shutting_down, cancel long jobs, finish
//    pending GL renders and send what is queued (at most shutdown_timeout), exit 0. SIGHUP: re-read
//    the configuration's scene and poses, reload the scene and environment, empty the UV cache.
//  * Service manager (kiosk::Notifier): STATUS= lines during start-up, READY=1 once GL, the scene,
//    the devices and the sockets are up; WATCHDOG=1 from this loop at half WatchdogSec, but only while
//    every worker makes progress (a job stuck longer than hang_timeout, such as a hung GL call, stops
//    the pings so systemd restarts the service); RELOADING=1 ... READY=1 around SIGHUP; STOPPING=1.
//  * Sockets: those the service manager passes (socket activation) are used as they are; the daemon
//    binds its own Unix socket (and TCP when configured) only when none is passed.
//  * Kiosk (kiosk_integration.cpp), only for the sections the configuration has: [gpio] buttons and
//    "rendering" outputs (on while a GL render is in flight), a [camera] feeding environment faces
//    (captured on the GL thread, only while a current view samples them), and the kiosk view: a
//    render that asks for exactly [scene.pose] is rendered from the current kiosk pose.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "geometry/image.h"
#include "protocol/messages.h"
#include "server/config.h"
#include "server/event_loop.h"
#include "server/gl_worker.h"
#include "server/job_thread.h"
#include "server/kiosk_devices.h"
#include "server/listener.h"
#include "server/memory_budget.h"
#include "server/mesh_table.h"
#include "server/render_scheduler.h"
#include "server/session.h"
#include "kiosk/camera_face_feeder.h"
#include "kiosk/gpio_controller.h"
#include "kiosk/watchdog_pinger.h"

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
  const std::string& socket_path() const { return socket_path_; }
  std::optional<uint16_t> tcp_port() const { return tcp_port_; }
  // The pose a render asking for the configured default pose gets now.
  const kiosk::Pose& kiosk_pose() const;
  uint64_t environment_generation() const { return gl_->environment_generation(); }
  // Environment uploads to the renderer: whole ones, and faces in all (a camera frame feeding one
  // face costs one). Not in the stats reply: its layout is frozen for protocol version 1.
  uint64_t environment_full_uploads() const { return gl_->counters().environment_full_uploads; }
  uint64_t environment_face_uploads() const { return gl_->counters().environment_face_uploads; }
  // Jobs posted and not yet answered (tests wait for them to settle).
  size_t jobs_in_flight() const { return jobs_in_flight_; }

 private:
  struct RenderJob {
    uint64_t request_id = 0;
    protocol::Render request;
    std::chrono::steady_clock::time_point received;
  };

  Server(const ServerConfig& config, KioskDevices devices);
  Status start();
  Status start_listeners();
  Status take_passed_sockets(std::vector<kiosk::PassedSocket> passed);
  Status bind_own_sockets();
  Status add_listener(int fd);

  // Connections (connections.cpp).
  void on_accept(int listen_fd);
  void refuse_connection(UniqueFd fd, const std::string& why);
  std::optional<protocol::MessageError> admit_body(Session& s, const protocol::FrameHeader& header);
  std::optional<protocol::MessageError> body_refusal(Session& s, const protocol::FrameHeader& header);
  void on_session_event(Session& s, uint32_t events);
  bool reading_paused(const Session& s) const;
  void read_requests(Session& s);
  void handle_buffered(Session& s);
  void flush(Session& s);
  void update_interest(Session& s);
  void close_dead_sessions();
  void close_session(Session& s);
  void check_timers();
  Session* find(ClientId id);
  size_t connections_of(const PeerKey& peer) const;

  // Replies. A reply that does not fit the output bound becomes a limit_exceeded error.
  template <class T>
  void send(Session& s, const T& message, uint64_t request_id);
  void queue_reply(Session& s, uint64_t request_id, uint16_t type, JobOutcome outcome);
  void send_error(Session& s, uint64_t request_id, protocol::ErrorCode code, uint16_t failed_type, std::string detail);
  void send_error(Session& s, uint64_t request_id, uint16_t failed_type, const protocol::MessageError& error);

  // Requests (dispatch.cpp).
  void handle_frame(Session& s, protocol::Frame& frame);
  void handle(Session& s, uint64_t id, const protocol::Hello& m);
  void handle(Session& s, uint64_t id, const protocol::SelectScene& m);
  void handle(Session& s, uint64_t id, protocol::UploadMesh& m);
  void handle(Session& s, uint64_t id, const protocol::UploadEnvironment& m);
  void handle(Session& s, uint64_t id, const protocol::Render& m);
  void handle(Session& s, uint64_t id, const protocol::GetUvs& m);
  void handle(Session& s, uint64_t id, const protocol::GetStats& m);
  void handle(Session& s, uint64_t id, const protocol::Ping& m);
  void handle(Session& s, uint64_t id, const protocol::ReleaseMesh& m);
  void handle(Session& s, uint64_t id, const protocol::ReleaseFrame& m);
  void handle(Session& s, uint64_t id, const protocol::GetResources& m);
  void handle(Session& s, uint64_t id, const protocol::KeepMesh& m);
  protocol::HelloReply hello_reply(const Session& s, uint32_t version) const;

  // Jobs (jobs.cpp).
  std::shared_ptr<CancelToken> start_job(Session& s);
  void finish_job(ClientId client, const std::shared_ptr<CancelToken>& token);
  void post_upload(Session& s, protocol::Frame frame, Reservation input);
  void post_environment(ClientId client, uint64_t id, std::shared_ptr<CancelToken> token, gl::CubeFaces faces, Reservation work);
  void on_mesh_decoded(ClientId client, uint64_t id, std::shared_ptr<Mesh> mesh, std::optional<protocol::MessageError> error,
                       Reservation memory);
  void pump_renders();
  bool render_ready(ClientId client, bool trace);
  bool memfd_room(Session& s, const protocol::Render& m);
  void dispatch_render(ClientId client, RenderJob job, bool trace);
  void on_render_done(ClientId client, uint64_t id, bool trace, bool atlas_mode, JobOutcome outcome);
  void release_read_memfd_frames(Session& s);

  // Signals and lifecycle (server.cpp).
  void on_signal();
  void reload();
  void begin_shutdown();
  bool shutdown_complete() const;
  void on_watchdog_timer();
  bool workers_progressing();

  // Kiosk (kiosk_integration.cpp).
  Status start_notifier();
  Status start_devices();
  Status load_configured_scene();
  void on_gpio_action(kiosk::GpioAction action, unsigned line);
  void next_scene();
  void next_pose();
  void reload_environment();
  void select_scene_object(const protocol::SceneObject& object, std::function<void(bool)> done);
  void on_camera_ready();
  void set_rendering_output(bool on);
  protocol::Render with_kiosk_pose(const protocol::Render& request) const;

  // Declared first, destroyed last: everything below may hold a Reservation of it.
  ServerConfig config_;
  MemoryBudget budget_;
  KioskDevices devices_;
  std::unique_ptr<LoopMailbox> mailbox_;
  std::optional<EventLoop> loop_;
  std::optional<UnixListener> unix_;
  std::vector<UniqueFd> passed_;   // listening sockets the service manager passed
  std::string socket_path_;
  UniqueFd tcp_;
  std::optional<uint16_t> tcp_port_;
  UniqueFd signals_;
  std::vector<EventLoop::Token> listener_tokens_;

  std::unordered_map<ClientId, std::unique_ptr<Session>> sessions_;
  ClientId next_client_ = 1;
  std::vector<uint8_t> read_scratch_ = std::vector<uint8_t>(64 << 10);

  MeshTable meshes_;
  RenderScheduler<RenderJob> gl_renders_;
  RenderScheduler<RenderJob> trace_renders_;
  bool gl_render_in_flight_ = false;
  bool trace_in_flight_ = false;
  size_t jobs_in_flight_ = 0;
  uint64_t jobs_cancelled_ = 0;

  std::unique_ptr<kiosk::Notifier> notifier_;
  std::optional<kiosk::WatchdogPinger> watchdog_;
  bool watchdog_withheld_ = false;
  std::unique_ptr<kiosk::GpioController> gpio_;
  std::unique_ptr<kiosk::CameraSource> camera_source_;
  std::unique_ptr<kiosk::CameraFaceFeeder> camera_;
  EventLoop::Token camera_token_ = 0;
  bool camera_job_in_flight_ = false;
  std::vector<protocol::SceneObject> scene_cycle_;
  size_t scene_index_ = 0;
  size_t pose_index_ = 0;                // 0: default_pose, i: presets[i - 1]

  bool stopping_ = false;
  std::chrono::steady_clock::time_point stop_deadline_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_timer_check_ = started_;
  protocol::StatsReply stats_;

  // The worker threads and the GL thread's state, last: on destruction the workers are stopped and
  // joined (GlWorker is destroyed on its own thread, where its context is current) before anything
  // above goes away.
  std::unique_ptr<GlWorker> gl_;  // used only on gl_thread_
  std::unique_ptr<JobThread> decode_thread_;
  std::unique_ptr<JobThread> trace_thread_;
  std::unique_ptr<JobThread> gl_thread_;
};

}  // namespace envmap::server
