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
//    send what is queued (at most shutdown_timeout), exit 0. SIGHUP: reload the configured scene and
//    environment, empty the UV cache.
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
#include "server/listener.h"
#include "server/mesh_table.h"
#include "server/render_scheduler.h"
#include "server/render_service.h"
#include "server/scene_state.h"
#include "server/session.h"
#include "server/uv_cache.h"

namespace envmap::server {

class Server {
 public:
  // Binds the listeners, creates the GL context and loads the scene; any failure is returned.
  static Result<std::unique_ptr<Server>> create(const ServerConfig& config);
  ~Server();

  // Runs until SIGTERM/SIGINT (or request_stop()); returns the exit status (0 after a clean stop).
  int run();
  // Starts the shutdown as SIGTERM does (from a handler on the loop's thread).
  void request_stop();
  const std::string& socket_path() const { return unix_->path(); }
  std::optional<uint16_t> tcp_port() const { return tcp_port_; }

 private:
  struct RenderJob {
    uint64_t request_id = 0;
    protocol::Render request;
    std::chrono::steady_clock::time_point received;
  };

  explicit Server(const ServerConfig& config);
  Status start();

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

  ServerConfig config_;
  std::optional<EventLoop> loop_;
  std::optional<UnixListener> unix_;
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
  UvGenerator uv_generator_;
  Image frame_;                                   // reused by every render
  protocol::UvBufferReply uv_reply_;              // reused by every get_uvs

  bool stopping_ = false;
  std::chrono::steady_clock::time_point stop_deadline_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_stall_check_ = started_;
  protocol::StatsReply stats_;
};

}  // namespace envmap::server
