// The state the GL thread owns, and the jobs it runs on it: the one GL context (RenderService), the
// scene, and the kiosk camera's copy of the faces. UV buffers are the UV thread's (uv_worker.h):
// an atlas-mode render arrives here with its buffer made, and the GL thread only draws. Created on the
// GL thread and used only there (the work queue and the request handler post closures that call it
// through the GL JobThread, work_queue.h), so none of it needs a lock; what the event loop may read
// (counters, the scene snapshot for the ray tracer) is published through atomics and a mutex below.
//
// Memory: every job reserves from the budget before it allocates (work_estimates.h), and after every
// scene change the scene's footprint is measured again into one Scene reservation, so the budget
// reports what the scene really holds.
#pragma once

#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>

#include "common/cancel.h"
#include "geometry/image.h"
#include "geometry/scene.h"
#include "geometry/uv_generator.h"
#include "kiosk/camera_face_feeder.h"
#include "protocol/messages.h"
#include "server/job_outcome.h"
#include "server/memfd.h"
#include "server/memory_budget.h"
#include "server/render_service.h"
#include "server/scene_state.h"
#include "server/uv_worker.h"

namespace envmap::server {

struct GlWorkerOptions {
  RenderServiceOptions render;
  SceneConfig scene;
  size_t uv_cache_entries = 8;  // the UV thread's (UvWorkerOptions)
  protocol::Limits limits;
};

class GlWorker {
 public:
  using Clock = std::chrono::steady_clock;
  // On the GL thread: creates the context. The scene is empty until load_scene().
  static Result<std::unique_ptr<GlWorker>> create(const GlWorkerOptions& options, MemoryBudget& budget);

  // ---- Jobs (GL thread) ----
  // The built-in default scene, then `configured` (the configuration's [scene]) when given.
  Status load_scene(const std::optional<protocol::SelectScene>& configured);
  // A GL render (not raytrace: trace_job.h), answered through `answer` on this thread. `memfd` is
  // the connection's memfd charge already reserved for a raw memfd frame (empty otherwise). `uvs`:
  // an atlas mode's buffer, made on the UV thread; one made for an older mirror than the scene's now
  // (a select_scene came between) is not drawn, and the renderer makes the frame's own, as it does
  // without one.
  //
  // With deferred readback (RenderService::deferred_readback: pixel-buffer readback on a GPU) the
  // frame is drawn, its copy out of the framebuffer started, and the answer waits in readback: the
  // next render's job reads it after drawing its own frame, so that the GPU's copy of one frame runs
  // while the CPU submits the next; finish_readbacks() reads the rest (the GL thread's idle work,
  // job_thread.h). Answers come in the order the renders came, whichever way each was read back: an
  // answer given at once (a failure, a direct readback) first finishes the frames in readback. The
  // other jobs below finish them first too, so no frame waits behind a scene change or a camera frame.
  using RenderAnswer = std::function<void(JobOutcome)>;
  void render(const RenderTask& task, const CancelToken& cancel, Reservation memfd, std::optional<RenderUvs> uvs,
              RenderAnswer answer);
  // Reads back and answers every frame in readback, oldest first (a no-op without any).
  void finish_readbacks();
  size_t frames_in_readback() const { return in_readback_.size(); }
  // Set at creation (a context rebuilt after a reset keeps its backend's mode): safe anywhere.
  bool deferred_readback() const { return deferred_readback_; }
  std::optional<protocol::MessageError> select(const protocol::SelectScene& request,
                                               std::shared_ptr<const Mesh> uploaded);
  std::optional<protocol::MessageError> set_environment(gl::CubeFaces faces);
  // The kiosk camera: a frame is ready (dispatch into the faces, update the scene's changed faces).
  void camera_frame(kiosk::CameraFaceFeeder& camera);
  // Which faces the views sample, after a frame: from the last atlas-mode frame's UV buffer, or
  // every face for other modes (`all`).
  void note_used_faces(kiosk::CameraFaceFeeder& camera, bool all);

  // Hears, on the GL thread, each change of the environment (its new generation and the faces it
  // changed) and of the scene (the mirror, its transform, the room) as events (SPEC.md §5.19).
  void set_change_listener(std::function<void(std::vector<protocol::Event>)> listener) {
    change_listener_ = std::move(listener);
  }

  // The atlas texture as get_atlas delivers it (SPEC.md §5.17): built from the renderer's faces with
  // its layout (the very texels its atlas texture holds), reserved from the budget first, encoded
  // here. `memfd` is the connection's memfd charge already reserved (empty for inline).
  JobOutcome get_atlas(const protocol::GetAtlas& request, uint64_t request_id, Reservation memfd);

  // ---- Any thread ----
  // The atlas get_atlas would send now, as of the last scene change (what the loop checks a
  // get_atlas against before it becomes a job).
  AtlasLayout atlas_layout() const;
  // The scene as the ray tracer needs it, as of the last scene change (shared, immutable).
  std::shared_ptr<const Scene> scene_snapshot() const;
  // The mirror as the UV thread needs it, as of the last scene change (shared, immutable).
  std::shared_ptr<const MirrorSnapshot> mirror_snapshot() const;
  bool scene_has_room() const { return has_room_.load(std::memory_order_acquire); }
  uint64_t environment_generation() const { return environment_generation_.load(std::memory_order_acquire); }
  struct Counters {
    uint64_t frames_rendered = 0;
    // Atlas-mode frames whose buffer the renderer made itself: the UV thread's was for a mirror
    // replaced meanwhile (the UV thread counts the rest: UvWorker).
    uint64_t uv_buffers_generated = 0;
    uint64_t environment_full_uploads = 0;
    uint64_t environment_face_uploads = 0;
  };
  Counters counters() const;
  // Set at creation, never changed: safe anywhere.
  bool has_gl() const { return has_gl_; }
  const std::string& backend_name() const { return backend_name_; }
  const std::string& describe() const { return describe_; }
  const gl::BackendSelection& backend_selection() const { return backend_selection_; }
  // The next frame sequence number (shared with the trace thread: one count of frames for the daemon).
  uint64_t next_frame_sequence() { return frames_rendered_.fetch_add(1, std::memory_order_acq_rel) + 1; }

 private:
  GlWorker(std::unique_ptr<RenderService> service, const GlWorkerOptions& options, MemoryBudget& budget);
  // After any change of the scene: the snapshot, the published values and the Scene reservation.
  void scene_changed();
  // The events of what changed since the listener last heard (scene_changed calls it).
  void notify_changes();
  // The bytes the scene and the renderer's buffers hold now (work_estimates.h).
  uint64_t footprint() const;
  void publish_counters();

  // A render whose answer waits for its readback (and what the answer's timings need).
  struct InReadback {
    RenderTask task;
    gl::RenderMode mode = gl::RenderMode::AtlasProj;
    Reservation memfd;  // the connection's memfd charge
    Reservation work;   // the frame's work memory, its pixel buffer's included
    std::optional<WritableMemfd> target;
    gl::Renderer::FrameTicket ticket;
    Clock::time_point dequeued, start;
    std::optional<double> uv_stage_ms;  // a buffer brought from the UV thread, and its time there
    RenderAnswer answer;
    uint64_t environment_generation = 0;   // the one drawn (a camera frame may land before the readback)
    uint64_t start_ns = 0, finish_ns = 0;  // its two turns on the GL thread (one with direct readback)
  };
  // The render up to its readback: the outcome when it is answered at once, nullopt when it went
  // into readback (in_readback_).
  std::optional<JobOutcome> start_render(const RenderTask& task, const CancelToken& cancel, Reservation memfd,
                                         std::optional<RenderUvs> uvs, const RenderAnswer& answer);
  void finish_oldest_readback();
  JobOutcome frame_reply(InReadback& r);
  JobOutcome render_failed(const Error& error);

  std::unique_ptr<RenderService> service_;
  GlWorkerOptions options_;
  MemoryBudget& budget_;
  SceneState scene_;
  Image frame_;                     // reused by renders; given back when large (footprint())
  kiosk::FaceImages camera_faces_;  // the faces the camera writes into, synced with scene_
  uint64_t camera_faces_generation_ = ~uint64_t{0};
  std::function<void(std::vector<protocol::Event>)> change_listener_;
  uint64_t notified_environment_ = 0;  // the generations the listener last heard of
  uint64_t notified_geometry_ = 0;
  uint64_t atlas_memfds_ = 0;  // atlas memfds made: their sequences are kAtlasSequenceBase + this
  Reservation scene_memory_;
  std::deque<InReadback> in_readback_;  // oldest first

  const bool has_gl_;
  const bool deferred_readback_;
  const std::string backend_name_;
  const std::string describe_;
  const gl::BackendSelection backend_selection_;
  mutable std::mutex snapshot_mutex_;
  std::shared_ptr<const Scene> snapshot_;
  std::shared_ptr<const MirrorSnapshot> mirror_snapshot_;
  std::atomic<bool> has_room_{true};
  std::atomic<uint64_t> environment_generation_{0};
  std::atomic<int> face_width_{0};
  std::atomic<uint64_t> frames_rendered_{0};
  std::atomic<uint64_t> pub_uv_generated_{0}, pub_env_full_{0}, pub_env_faces_{0};
};

}  // namespace envmap::server
