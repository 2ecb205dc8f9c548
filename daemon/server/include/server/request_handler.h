// What each request does: decoding it, checking the connection's state (hello first, the version's
// types, shutting down) and the request's cost, then answering at once (the cheap requests) or
// making it a job (WorkQueue). It owns the uploaded meshes (MeshTable). The transport hands it every
// complete frame (it is the daemon's RequestSink); its replies go out through the transport.
// Event-loop thread only; the jobs it posts run on the workers and post their results back.
//
// Policies (each documented in envmapd --help and in SPEC.md §10):
//  * Budget: every request's memory is estimated and reserved before the work (work_estimates.h);
//    what does not fit is answered over_budget (busy on a version 1 connection) and nothing else is
//    disturbed. An upload's body is reserved from its header, before it arrives (admit_upload).
//  * Meshes belong to their uploader's connection: released when it closes, unless kept (keep_mesh,
//    persistent_mesh_uids); another connection can neither release nor keep them. Per peer, at most
//    max_meshes_per_peer and max_mesh_bytes_per_peer.
//  * A render that does not fit the limits is refused before it is scheduled: a raw frame past
//    max_frame_bytes (SPEC §5.6, with the padding), a memfd image past max_memfd_bytes, a mode the
//    renderer has not got. A render that asks for exactly [scene.pose] gets the current kiosk pose.
//  * get_atlas is a job on the GL thread like get_uvs; with memfd delivery it counts among the
//    connection's memfd frames (SPEC.md §6.1) and, at that bound, is answered busy at once rather than
//    waiting (a render waits instead, because it can be superseded; an atlas request cannot).
//  * subscribe sets the connection's event mask; the events themselves come from the transport.
//  * SIGTERM: every request but hello is answered shutting_down.
//  * Saved state (when a StateStore is given): a select_scene and an upload_environment that were
//    applied, and keep_mesh and the release of a kept mesh, are recorded (state_recording.h).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>

#include "geometry/mesh.h"
#include "protocol/messages.h"
#include "server/config.h"
#include "server/memory_budget.h"
#include "server/mesh_table.h"
#include "server/state_store.h"
#include "server/transport.h"
#include "server/work_queue.h"

namespace envmap::server {

class KioskController;

class RequestHandler final : public RequestSink {
 public:
  RequestHandler(const ServerConfig& config, MemoryBudget& budget, Transport& transport, WorkQueue& work,
                 const KioskController& kiosk, protocol::StatsReply& stats);
  RequestHandler(const RequestHandler&) = delete;
  RequestHandler& operator=(const RequestHandler&) = delete;

  // RequestSink.
  std::optional<protocol::MessageError> admit_upload(Session& s, const protocol::FrameHeader& header) override;
  void on_frame(Session& s, protocol::Frame& frame) override;
  bool has_pending_work(const Session& s) const override { return work_.has_pending_render(s.id); }
  void on_session_closed(Session& s) override;

  // Where the scene clients set is recorded; null: nowhere. Set before the first request.
  void save_state_in(StateStore* store) { state_ = store; }
  // Start-up: the kept meshes of the saved state, under their old ids; returns those restored.
  std::vector<KeptMeshRecord> restore_kept_meshes(const std::vector<KeptMeshRecord>& saved);

  // SIGTERM: from now on only hello is answered (shutting_down to everything else).
  void begin_shutdown() { stopping_ = true; }

 private:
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
  void handle(Session& s, uint64_t id, const protocol::GetAtlas& m);
  void handle(Session& s, uint64_t id, const protocol::Subscribe& m);
  protocol::HelloReply hello_reply(const Session& s, uint32_t version) const;
  // From a worker thread, for a job whose reply is ack or an error: the event loop sends `error`
  // (from request `type`), or ack without one, if the client is still connected, and ends the job.
  void answer_from_mailbox(ClientId client, uint64_t id, uint16_t type, std::shared_ptr<CancelToken> token,
                           std::optional<protocol::MessageError> error);

  // Uploads (uploads.cpp): decoded on the decode thread, an environment then applied on the GL thread.
  void post_upload(Session& s, protocol::Frame frame, Reservation input);
  void post_environment(ClientId client, uint64_t id, std::shared_ptr<CancelToken> token, gl::CubeFaces faces,
                        Reservation work, std::optional<WireRequest> upload);
  void on_mesh_decoded(ClientId client, uint64_t id, std::shared_ptr<Mesh> mesh,
                       std::optional<protocol::MessageError> error, Reservation memory);

  const ServerConfig& config_;
  MemoryBudget& budget_;
  Transport& transport_;
  WorkQueue& work_;
  const KioskController& kiosk_;
  protocol::StatsReply& stats_;
  MeshTable meshes_;
  StateStore* state_ = nullptr;
  bool stopping_ = false;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace envmap::server
