// The daemon's work: the job threads, the GL thread's state (GlWorker), the order in which
// a connection's jobs take effect, render scheduling, and the count of jobs in flight that shutdown
// and the watchdog look at. RequestHandler decides what a request's job is; this part decides when
// and where it runs. The event loop posts and takes results back through the LoopMailbox; nothing
// here blocks it. Without start_gl() there is no GlWorker: the job order, the threads and the
// progress checks are tested so (work_queue_test.cpp).
//
// Threads: the GL, UV, trace and decode threads (job_thread.h). What each owns and runs, how results
// come back, cancellation and the watchdog: docs/DESIGN.md §3, "Threads".
//
// Policies (each documented in envmapd --help and in SPEC.md §10):
//  * Requests of a connection take effect in the order they arrive: while its upload, select_scene
//    or get_uvs is in flight (start_job .. finish_job) the connection's later requests wait. Replies
//    to renders may come after replies to later cheap requests (match them by request id).
//  * Renders: one pending and one in flight per connection; a newer one supersedes the pending one
//    (error superseded to the old id) and cancels an in-flight trace. Clients are served round-robin,
//    one trace at a time, and GL renders as a two-stage pipeline: while the GL thread draws and reads
//    back one frame, the UV thread makes the next render's UV buffer, another client's or, once its
//    frame is drawing, the same client's pending one (at most two GL renders in flight, one of them
//    in the UV stage; --render-pipeline-depth 1: one, and one per connection). With deferred
//    readback (--readback: pixel-buffer readback on a GPU) a frame's copy out of the GPU is a third
//    stage, read on the GL thread after the next frame's draw: three in flight.
//  * Backpressure on renders: a client's render waits until at most render_ready_bytes of its
//    replies are unsent, and while it has max_memfd_frames memfd frames (or max_memfd_bytes) in
//    flight; version 1 has no release_frame, so its frames count as released once read (SIOCOUTQ).
//  * Progress: a job stuck longer than hang_timeout (such as a hung GL call) makes
//    workers_progressing() false, and the daemon stops feeding the watchdog.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

#include "common/cancel.h"
#include "kiosk/camera_face_feeder.h"
#include "protocol/messages.h"
#include "server/config.h"
#include "server/gl_worker.h"
#include "server/job_thread.h"
#include "server/memory_budget.h"
#include "server/render_scheduler.h"
#include "server/transport.h"
#include "server/uv_worker.h"

namespace envmap::server {

class WorkQueue {
 public:
  // Starts the four threads. `transport` carries the replies and the connections' waiting frames.
  WorkQueue(const ServerConfig& config, MemoryBudget& budget, LoopMailbox& mailbox, Transport& transport,
            protocol::StatsReply& stats);
  // Jobs should have been cancelled first (cancel_all): the GlWorker goes on its own thread, where
  // its context is current; then the threads are joined.
  ~WorkQueue();
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  // Creates the GL context and the renderer on the GL thread.
  Status start_gl(const GlWorkerOptions& options);
  bool has_gl_worker() const { return gl_ != nullptr; }
  // The GL thread's state. From the loop only what GlWorker publishes for it (counters, describe,
  // has_gl, the scene snapshot); everything else in a job posted to gl_thread().
  GlWorker& gl() { return *gl_; }
  const GlWorker& gl() const { return *gl_; }
  JobThread& gl_thread() { return *gl_thread_; }
  // The UV thread's state (UvWorker), used only in jobs posted to uv_thread(); counters anywhere.
  UvWorker& uv() { return *uv_; }
  const UvWorker& uv() const { return *uv_; }
  JobThread& uv_thread() { return *uv_thread_; }
  JobThread& decode_thread() { return *decode_thread_; }
  LoopMailbox& mailbox() { return mailbox_; }

  // The kiosk side of GL renders: `rendering` hears when one starts and ends (the GPIO output), and
  // the camera, when there is one, is told which faces each view sampled.
  void observe_renders(kiosk::CameraFaceFeeder* camera, std::function<void(bool)> rendering);
  kiosk::CameraFaceFeeder* camera() const { return camera_; }
  // Every change of the environment or the scene the GL thread makes, as the event clients may
  // subscribe to (SPEC.md §5.19); `on_loop` runs on the event loop.
  void observe_scene(std::function<void(const protocol::Event&)> on_loop);

  // A job of the connection: its later requests wait until finish_job() (then they go on).
  std::shared_ptr<CancelToken> start_job(Session& s);
  void finish_job(ClientId client, const std::shared_ptr<CancelToken>& token);
  // A job of the daemon itself (SIGHUP, the kiosk): `work` runs on the GL thread, `done` then runs
  // on the loop with its result. Counted in jobs_in_flight().
  template <class Work, class Done>
  void run_on_gl(Work work, Done done) {
    ++jobs_in_flight_;
    gl_thread_->post([this, work, done] {
      auto result = work(*gl_);
      mailbox_.post([this, result, done] {
        --jobs_in_flight_;
        done(result);
      });
    });
  }

  // A render the handler admitted (limits, pose, delivery): queued for its thread, superseding the
  // connection's pending one.
  void submit_render(Session& s, uint64_t request_id, protocol::Render request);
  // Starts the next ready render on each thread that has none in flight.
  void pump_renders();
  bool has_pending_render(ClientId client) const {
    return gl_renders_.has_pending(client) || trace_renders_.has_pending(client);
  }
  // A version 1 client's render waits for it to read its memfd frames: the loop must poll.
  bool waits_for_memfd_reads();

  // The connection closes: its jobs stop, its pending render goes.
  void forget(Session& s);
  // Every connection's long jobs stop (destruction).
  void cancel_all();
  // SIGTERM: long jobs stop and are answered shutting_down, pending traces are answered now; pending
  // GL renders are still done.
  void begin_shutdown();
  // Nothing pending, in flight or posted.
  bool idle() const;
  // False once a worker has been inside one job without progress for longer than hang_timeout;
  // `report` logs it (once, the caller says when).
  bool workers_progressing(bool report);

  size_t jobs_in_flight() const { return jobs_in_flight_; }
  uint64_t jobs_cancelled() const { return jobs_cancelled_; }

 private:
  struct RenderJob {
    uint64_t request_id = 0;
    protocol::Render request;
    std::chrono::steady_clock::time_point received;
  };

  bool render_ready(ClientId client, bool trace);
  // GL renders in flight at most: render_pipeline_depth, one more with deferred readback.
  size_t gl_pipeline_limit() const;
  bool memfd_room(Session& s, const protocol::Render& m);
  void dispatch_render(ClientId client, RenderJob job, bool trace);
  // A GL render's draw, on the GL thread, with the buffer its UV stage made (or none).
  void post_gl_stage(ClientId client, std::shared_ptr<RenderTask> task, std::shared_ptr<CancelToken> token,
                     std::shared_ptr<Reservation> memfd, std::shared_ptr<std::optional<RenderUvs>> uvs);
  void on_render_done(ClientId client, const RenderTask& task, bool trace, JobOutcome outcome);
  void release_read_memfd_frames(Session& s);

  const ServerConfig& config_;
  MemoryBudget& budget_;
  LoopMailbox& mailbox_;
  Transport& transport_;
  protocol::StatsReply& stats_;

  kiosk::CameraFaceFeeder* camera_ = nullptr;
  std::function<void(bool)> rendering_;

  RenderScheduler<RenderJob> gl_renders_;
  RenderScheduler<RenderJob> trace_renders_;
  // GL renders dispatched and not yet answered (at most config_.render_pipeline_depth), and whether
  // one of them is in the UV stage.
  size_t gl_renders_in_flight_ = 0;
  bool uv_stage_busy_ = false;
  bool trace_in_flight_ = false;
  bool stopping_ = false;
  size_t jobs_in_flight_ = 0;
  uint64_t jobs_cancelled_ = 0;

  // Last: on destruction the workers are stopped and joined (GlWorker is destroyed on its own
  // thread) before anything above goes away.
  std::unique_ptr<GlWorker> gl_;  // used only on gl_thread_
  std::unique_ptr<UvWorker> uv_;  // used only on uv_thread_
  std::unique_ptr<JobThread> decode_thread_;
  std::unique_ptr<JobThread> trace_thread_;
  std::unique_ptr<JobThread> gl_thread_;
  std::unique_ptr<JobThread> uv_thread_;  // last: stopped first, so it posts nothing to a GL thread gone
};

}  // namespace envmap::server
