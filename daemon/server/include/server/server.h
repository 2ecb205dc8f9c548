// The daemon: listeners, sessions, the render scheduler and the GL service on one event loop.
//
// Policies (each documented in envmapd --help and in SPEC.md's daemon notes):
//  * Requests are handled in the order they arrive on a connection; replies to renders may come
//    after replies to later non-render requests (match them by request id).
//  * Renders: one pending per client; a newer one supersedes it (error Superseded to the old id).
//    One render is done per loop iteration, clients served round-robin, so I/O for everyone else is
//    handled between two frames.
//  * Backpressure: while more than read_pause_bytes of a client's replies are unsent its requests are
//    not read; its renders wait until at most render_ready_bytes are unsent (and can be superseded
//    meanwhile). A reply that does not fit max_output_bytes, or output that makes no progress for
//    stall_timeout, disconnects that client only.
//  * A message error gets an error reply and the connection stays usable; a framing error gets an
//    error (request id 0) and the connection is closed once it has been sent.
//  * SIGTERM/SIGINT: stop accepting, answer new requests with ShuttingDown, finish pending renders and
//    send what is queued (at most shutdown_timeout), exit 0. SIGHUP: re-read the configuration's
//    scene and poses (ServerConfig::reread_settings), reload the scene and environment, empty the UV
//    cache.
//  * Service manager (kiosk::Notifier): STATUS= lines during start-up, READY=1 once GL, the scene,
//    the devices and the sockets are up; WATCHDOG=1 from this loop at half WatchdogSec;
//    RELOADING=1 ... READY=1 around SIGHUP; STOPPING=1 when the shutdown begins.
//  * Sockets: those the service manager passes (socket activation) are used as they are; the daemon
//    binds its own Unix socket (and TCP when configured) only when none is passed.
//  * Kiosk (kiosk_integration.cpp), only for the sections the configuration has: [gpio] buttons
//    (next scene, next pose, reload environment) and "rendering" outputs driven around each render;
//    a [camera] feeding environment faces, captured only while a current view samples them.
//    The kiosk view: a render that asks for exactly [scene.pose] is rendered from the current kiosk
//    pose instead (scene.pose until a next-pose button steps to a preset); other poses are untouched.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "geometry/image.h"
#include "geometry/uv_generator.h"
#include "protocol/messages.h"
#include "server/config.h"
#include "server/event_loop.h"
#include "server/kiosk_devices.h"
#include "server/listener.h"
#include "server/mesh_table.h"
#include "server/render_scheduler.h"
#include "server/render_service.h"
#include "server/scene_state.h"
#include "server/session.h"
#include "server/uv_cache.h"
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
  uint64_t environment_generation() const { return scene_.environment_generation(); }
  // Environment uploads to the renderer: whole ones, and faces in all (a camera frame feeding one
  // face costs one). Not in the stats reply: its layout is frozen for protocol version 1.
  uint64_t environment_full_uploads() const { return renderer_->environment_full_uploads(); }
  uint64_t environment_face_uploads() const { return renderer_->environment_face_uploads(); }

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

  // Connections.
  void on_accept(int listen_fd);
  void on_session_event(Session& s, uint32_t events);
  void read_requests(Session& s);
  void flush(Session& s);
  void update_interest(Session& s);
  void close_dead_sessions();
  void check_stalls();
  Session* find(ClientId id);

  // Replies. send() applies the output bound: a reply that does not fit disconnects the client.
  template <class T>
  void send(Session& s, const T& message, uint64_t request_id, UniqueFd fd = {});
  void send_error(Session& s, uint64_t request_id, protocol::ErrorCode code, uint16_t failed_type, std::string detail);

  // Requests (dispatch.cpp).
  void handle_frame(Session& s, const protocol::Frame& frame);
  void handle(Session& s, uint64_t id, const protocol::Hello& m);
  void handle(Session& s, uint64_t id, const protocol::SelectScene& m);
  void handle(Session& s, uint64_t id, protocol::UploadMesh& m);
  void handle(Session& s, uint64_t id, const protocol::UploadEnvironment& m);
  void handle(Session& s, uint64_t id, const protocol::Render& m);
  void handle(Session& s, uint64_t id, const protocol::GetUvs& m);
  void handle(Session& s, uint64_t id, const protocol::GetStats& m);
  void handle(Session& s, uint64_t id, const protocol::Ping& m);
  void handle(Session& s, uint64_t id, const protocol::ReleaseMesh& m);
  protocol::HelloReply hello_reply(const Session& s, uint32_t version) const;

  // Rendering (render_job.cpp): one job per loop iteration.
  bool run_one_render();
  void render_job(Session& s, RenderJob& job);

  // Signals and lifecycle.
  void on_signal();
  void reload();
  void begin_shutdown();
  bool shutdown_complete() const;

  // Kiosk (kiosk_integration.cpp).
  Status start_notifier();
  Status start_devices();
  Status load_configured_scene();
  Status select_scene_object(const protocol::SceneObject& object);
  void on_gpio_action(kiosk::GpioAction action, unsigned line);
  void next_scene();
  void next_pose();
  void reload_environment();
  void on_camera_ready();
  // Around each loop iteration's render: "rendering" GPIO outputs, and the faces the views sample.
  void on_render_begin();
  void on_render_end();
  protocol::Render with_kiosk_pose(const protocol::Render& request) const;

  ServerConfig config_;
  KioskDevices devices_;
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

  std::unique_ptr<RenderService> renderer_;
  SceneState scene_;
  MeshTable meshes_;
  RenderScheduler<RenderJob> scheduler_;
  UvCache uv_cache_;
  UvGenerator uv_generator_{0};  // get_uvs buffers, on every core (the same buffer for any count)
  Image frame_;                                   // reused by every render
  protocol::UvBufferReply uv_reply_;              // reused by every get_uvs

  std::unique_ptr<kiosk::Notifier> notifier_;
  std::optional<kiosk::WatchdogPinger> watchdog_;
  std::unique_ptr<kiosk::GpioController> gpio_;
  std::unique_ptr<kiosk::CameraSource> camera_source_;
  std::unique_ptr<kiosk::CameraFaceFeeder> camera_;
  kiosk::FaceImages camera_faces_;       // the faces the camera writes into, synced with scene_
  uint64_t camera_faces_generation_ = ~uint64_t{0};
  std::vector<protocol::SceneObject> scene_cycle_;
  size_t scene_index_ = 0;
  size_t pose_index_ = 0;                // 0: default_pose, i: presets[i - 1]
  uint64_t frames_before_render_ = 0;
  uint64_t uv_count_before_render_ = 0;

  bool stopping_ = false;
  std::chrono::steady_clock::time_point stop_deadline_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_stall_check_ = started_;
  protocol::StatsReply stats_;
};

}  // namespace envmap::server
