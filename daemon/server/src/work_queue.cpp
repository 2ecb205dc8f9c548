// The work queue (work_queue.h): the worker threads, the order of a connection's jobs, render
// scheduling and the memfd frames renders leave in flight. The posted closures run on the workers;
// the callbacks they post back run here, on the event loop, and find their connection by id (it may
// have gone meanwhile: then the result is dropped and its memory released).
#include "server/work_queue.h"

#include <linux/sockios.h>
#include <sys/ioctl.h>

#include <string>

#include "common/log.h"
#include "protocol/codec.h"
#include "server/trace_job.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using protocol::MessageType;

namespace {
constexpr uint16_t type_of(MessageType t) { return static_cast<uint16_t>(t); }
}  // namespace

WorkQueue::WorkQueue(const ServerConfig& config, MemoryBudget& budget, LoopMailbox& mailbox, Transport& transport,
                     protocol::StatsReply& stats)
    : config_(config), budget_(budget), mailbox_(mailbox), transport_(transport), stats_(stats) {
  gl_thread_ = std::make_unique<JobThread>("envmapd-gl");
  trace_thread_ = std::make_unique<JobThread>("envmapd-trace");
  decode_thread_ = std::make_unique<JobThread>("envmapd-decode");
  uv_thread_ = std::make_unique<JobThread>("envmapd-uv");
}

WorkQueue::~WorkQueue() {
  // The UV thread first: its jobs read the GL worker's snapshots and post draws to the GL thread.
  uv_thread_.reset();
  // The GL state goes on the thread its context is current on.
  gl_thread_->run_and_wait([this] { gl_.reset(); });
}

Status WorkQueue::start_gl(const GlWorkerOptions& options) {
  Result<std::unique_ptr<GlWorker>> worker = Error{"not created"};
  gl_thread_->run_and_wait([&] { worker = GlWorker::create(options, budget_); });
  if (!worker) return worker.error();
  gl_ = std::move(worker.value());
  GlWorker* gl = gl_.get();
  // Frames in deferred readback are read once the GL thread has nothing else to do (GlWorker::render).
  gl_thread_->set_idle_work([this] {
    if (gl_) gl_->finish_readbacks();
  });
  const UvWorkerOptions uv_options{
      .cache_entries = options.uv_cache_entries, .limits = options.limits, .render = options.render};
  uv_ = std::make_unique<UvWorker>(uv_options, budget_,
                                   UvSceneSource{.mirror = [gl] { return gl->mirror_snapshot(); },
                                                 .atlas_layout = [gl] { return gl->atlas_layout(); }});
  gl_thread_->run_and_wait([this] { listen_to_scene(nullptr); });
  return ok_status();
}

void WorkQueue::listen_to_scene(std::function<void(const protocol::Event&)> on_loop) {
  gl_->set_change_listener([this, on_loop](std::vector<protocol::Event> events) {
    mailbox_.post([this, on_loop, events] {
      bool mirror = false;
      for (const protocol::Event& e : events) {
        if (on_loop) on_loop(e);
        mirror = mirror || e.kind == protocol::EventKind::SceneChanged;
      }
      // The UV thread lets go of what it kept for the old mirror now, not at its next job.
      if (mirror) uv_thread_->post([this] { uv_->scene_changed(); });
    });
  });
}

void WorkQueue::observe_renders(kiosk::CameraFaceFeeder* camera, std::function<void(bool)> rendering) {
  camera_ = camera;
  rendering_ = std::move(rendering);
}

void WorkQueue::observe_scene(std::function<void(const protocol::Event&)> on_loop) {
  gl_thread_->run_and_wait([this, on_loop] { listen_to_scene(on_loop); });
}

std::shared_ptr<CancelToken> WorkQueue::start_job(Session& s) {
  auto token = std::make_shared<CancelToken>();
  s.jobs.push_back(token);
  s.awaiting_job = true;
  ++jobs_in_flight_;
  return token;
}

void WorkQueue::finish_job(ClientId client, const std::shared_ptr<CancelToken>& token) {
  --jobs_in_flight_;
  if (token->stop_requested()) ++jobs_cancelled_;
  Session* s = transport_.find(client);
  if (!s) return;
  std::erase(s->jobs, token);
  s->awaiting_job = false;
  // The requests that waited behind the job go on now.
  transport_.handle_buffered(*s);
}

void WorkQueue::submit_render(Session& s, uint64_t request_id, protocol::Render request) {
  const uint16_t type = type_of(MessageType::Render);
  const bool trace = request.mode == protocol::RenderMode::Raytrace;
  // One pending render per connection, whichever thread it is for: the newest wins.
  RenderScheduler<RenderJob>& mine = trace ? trace_renders_ : gl_renders_;
  RenderScheduler<RenderJob>& other = trace ? gl_renders_ : trace_renders_;
  std::optional<RenderJob> old = other.cancel(s.id);
  if (std::optional<RenderJob> replaced =
          mine.submit(s.id, RenderJob{request_id, std::move(request), std::chrono::steady_clock::now()}))
    old = replaced;
  if (old) {
    ++stats_.frames_superseded;
    transport_.send_error(s, old->request_id, ErrorCode::Superseded, type,
                          "a newer render on this connection replaced it");
  }
  // A trace in flight is stopped by a newer pose: its answer (superseded) comes from the job.
  if (s.renders_in_flight > 0 && s.render_is_trace && s.render_token) s.render_token->request_stop();
}

bool WorkQueue::waits_for_memfd_reads() {
  // Workers wake the loop through the mailbox; only a render waiting for a v1 client to read its
  // memfd frames needs polling (the kernel says nothing when a peer reads).
  bool waiting = false;
  transport_.for_each_session([&](Session& s) {
    if (!s.memfd_frames.empty() && s.version < 2 && has_pending_render(s.id)) waiting = true;
  });
  return waiting;
}

void WorkQueue::forget(Session& s) {
  for (auto& token : s.jobs) token->request_stop();
  if (s.render_token && s.render_is_trace) s.render_token->request_stop();
  if (gl_renders_.cancel(s.id) || trace_renders_.cancel(s.id))
    log_debug(s.name + ": pending render dropped with the connection");
}

void WorkQueue::cancel_all() {
  transport_.for_each_session([](Session& s) {
    for (auto& token : s.jobs) token->request_stop();
  });
}

void WorkQueue::begin_shutdown() {
  stopping_ = true;
  // Long jobs (traces, UV buffers, uploads) stop at their next poll and are answered shutting_down;
  // pending traces are answered now. GL renders, a frame each, are finished.
  transport_.for_each_session([](Session& s) {
    for (auto& token : s.jobs) token->request_stop();
    if (s.render_is_trace && s.render_token) s.render_token->request_stop();
  });
  trace_renders_.drain([this](ClientId client, RenderJob job) {
    if (Session* s = transport_.find(client))
      transport_.send_error(*s, job.request_id, ErrorCode::ShuttingDown, type_of(MessageType::Render),
                            "the daemon is shutting down");
  });
}

bool WorkQueue::idle() const {
  return gl_renders_.empty() && trace_renders_.empty() && gl_renders_in_flight_ == 0 && !trace_in_flight_ &&
         jobs_in_flight_ == 0;
}

bool WorkQueue::workers_progressing(bool report) {
  const auto now = std::chrono::steady_clock::now();
  for (JobThread* t : {gl_thread_.get(), uv_thread_.get(), trace_thread_.get(), decode_thread_.get()}) {
    const auto stalled = t->stalled_for(now);
    if (stalled > config_.hang_timeout) {
      if (report)
        log_error(t->name() + ": one job has made no progress for " +
                  std::to_string(std::chrono::duration_cast<std::chrono::seconds>(stalled).count()) +
                  " s; no longer feeding the watchdog, so the service manager can restart the daemon");
      return false;
    }
  }
  return true;
}

void WorkQueue::release_read_memfd_frames(Session& s) {
  // Version 1 has no release_frame: a frame counts as released once the client has read it, i.e.
  // once nothing the daemon sent is unread (SIOCOUTQ is the socket's unread send queue).
  if (s.version >= 2 || s.memfd_frames.empty() || !s.output.empty()) return;
  int unread = 0;
  if (::ioctl(s.socket.get(), SIOCOUTQ, &unread) == 0 && unread == 0) s.memfd_frames.clear();
}

bool WorkQueue::memfd_room(Session& s, const protocol::Render& m) {
  if (m.delivery != protocol::Delivery::Memfd) return true;
  release_read_memfd_frames(s);
  // The frames of renders in flight count as delivered: they will be.
  return s.memfd_frames.size() + s.memfd_renders_in_flight < config_.max_memfd_frames &&
         s.memfd_bytes() + s.memfd_bytes_in_flight + memfd_frame_bytes(m) <= config_.max_memfd_bytes;
}

bool WorkQueue::render_ready(ClientId client, bool trace) {
  Session* s = transport_.find(client);
  if (!s) return true;  // popped and dropped
  // A second GL render of the connection starts its UV stage once the one before it is drawing (it
  // is answered after that one: the GL thread takes them in order); a trace waits for none in flight.
  if (s->renders_in_flight > 0) {
    const bool overlap = !trace && !s->render_is_trace && s->renders_in_flight == 1 && !s->render_in_uv_stage &&
                         config_.render_pipeline_depth >= 2;
    if (!overlap) return false;
  }
  // A client still holding unsent frames, or its share of memfd frames, waits (its render stays
  // pending and supersedable).
  if (s->output.bytes_queued() > config_.render_ready_bytes) return false;
  const RenderJob* job = (trace ? trace_renders_ : gl_renders_).peek(client);
  return job == nullptr || memfd_room(*s, job->request);
}

void WorkQueue::pump_renders() {
  // The next GL render starts in the UV stage while the one before it draws: the pipeline holds one
  // render per stage.
  if (gl_renders_in_flight_ < gl_pipeline_limit() && !uv_stage_busy_)
    if (auto next = gl_renders_.pop_next([this](ClientId c) { return render_ready(c, false); }))
      dispatch_render(next->first, std::move(next->second), false);
  if (!trace_in_flight_)
    if (auto next = trace_renders_.pop_next([this](ClientId c) { return render_ready(c, true); }))
      dispatch_render(next->first, std::move(next->second), true);
}

size_t WorkQueue::gl_pipeline_limit() const {
  // A deferred readback is a third stage: one frame's copy, the next one's draw, a third one's UV buffer.
  const bool deferred = gl_ && gl_->deferred_readback();
  return config_.render_pipeline_depth + (deferred && config_.render_pipeline_depth >= 2 ? 1 : 0);
}

void WorkQueue::dispatch_render(ClientId client, RenderJob job, bool trace) {
  Session* s = transport_.find(client);
  if (!s) return;
  const protocol::Render& m = job.request;
  const uint16_t type = type_of(MessageType::Render);
  // A memfd frame's memory is the connection's until the client releases it (SPEC.md §6).
  Reservation memfd;
  if (m.delivery == protocol::Delivery::Memfd) {
    const uint64_t size = memfd_frame_bytes(m);
    memfd = budget_.try_reserve(MemoryUse::Memfd, size);
    if (memfd.empty())
      return transport_.send_error(*s, job.request_id, ErrorCode::OverBudget, type,
                                   budget_.refusal("this memfd frame", size));
    ++s->memfd_renders_in_flight;
    s->memfd_bytes_in_flight += size;
  }
  auto token = std::make_shared<CancelToken>();
  ++s->renders_in_flight;
  s->render_token = token;
  s->render_is_trace = trace;
  s->render_in_uv_stage = false;
  ++jobs_in_flight_;
  auto task = std::make_shared<RenderTask>(
      RenderTask{job.request_id, m, job.received, config_.limits, s->version, gl_->environment_generation()});
  auto memory = std::make_shared<Reservation>(std::move(memfd));
  const bool atlas = gl::mode_uses_uv_buffer(to_gl(m.mode));
  if (!trace) {
    if (gl_renders_in_flight_++ == 0 && rendering_) rendering_(true);
    if (!atlas || !gl_->has_gl()) return post_gl_stage(client, task, token, memory, nullptr);
    // The UV stage: the buffer is made on the UV thread, then the draw is queued on the GL thread
    // from there; the loop hears that the UV stage is free for the next render.
    uv_stage_busy_ = true;
    s->render_in_uv_stage = true;
    uv_thread_->post(
        [this, client, task, token, memory] {
          UvWorker::RenderUvsOrFailure made = uv_->render_uvs(*task, *token);
          mailbox_.post([this, client] {
            uv_stage_busy_ = false;
            if (Session* live = transport_.find(client)) live->render_in_uv_stage = false;
            pump_renders();
          });
          if (!made.uvs) {
            // Answered through the GL thread, after the draws queued before it: a connection's
            // renders are answered in the order they started.
            auto outcome = std::make_shared<JobOutcome>(std::move(made.failure));
            gl_thread_->post([this, client, task, outcome] {
              gl_->finish_readbacks();
              mailbox_.post(
                  [this, client, task, outcome] { on_render_done(client, *task, false, std::move(*outcome)); });
            });
            return;
          }
          post_gl_stage(client, task, token, memory, std::make_shared<std::optional<RenderUvs>>(std::move(made.uvs)));
        },
        token);
    return;
  }
  trace_in_flight_ = true;
  std::shared_ptr<const Scene> scene = gl_->scene_snapshot();
  trace_thread_->post(
      [this, client, task, token, memory, scene] {
        auto outcome = std::make_shared<JobOutcome>(trace_render(*scene, *task, *token, std::move(*memory), budget_,
                                                                 [this] { return gl_->next_frame_sequence(); }));
        mailbox_.post([this, client, task, outcome] { on_render_done(client, *task, true, std::move(*outcome)); });
      },
      token);
}

void WorkQueue::post_gl_stage(ClientId client, std::shared_ptr<RenderTask> task, std::shared_ptr<CancelToken> token,
                              std::shared_ptr<Reservation> memfd, std::shared_ptr<std::optional<RenderUvs>> uvs) {
  const bool atlas = gl::mode_uses_uv_buffer(to_gl(task->request.mode));
  gl_thread_->post(
      [this, client, task, token, memfd, uvs, atlas] {
        std::optional<RenderUvs> made = uvs ? std::move(*uvs) : std::nullopt;
        // Answered now, or once read back (a deferred readback: GlWorker::render).
        gl_->render(*task, *token, std::move(*memfd), std::move(made), [this, client, task](JobOutcome outcome) {
          auto answer = std::make_shared<JobOutcome>(std::move(outcome));
          mailbox_.post([this, client, task, answer] { on_render_done(client, *task, false, std::move(*answer)); });
        });
        if (camera_) gl_->note_used_faces(*camera_, !atlas);
      },
      token);
}

void WorkQueue::on_render_done(ClientId client, const RenderTask& task, bool trace, JobOutcome outcome) {
  const uint64_t id = task.request_id;
  --jobs_in_flight_;
  if (trace) {
    trace_in_flight_ = false;
    // A traced view may sample any face: the camera keeps them all fresh.
    if (camera_) gl_thread_->post([this] { gl_->note_used_faces(*camera_, true); });
  } else {
    if (--gl_renders_in_flight_ == 0 && rendering_) rendering_(false);
  }
  if (outcome.cancelled) ++jobs_cancelled_;
  Session* s = transport_.find(client);
  if (!s) return;
  if (task.request.delivery == protocol::Delivery::Memfd) {
    --s->memfd_renders_in_flight;
    s->memfd_bytes_in_flight -= memfd_frame_bytes(task.request);
  }
  if (--s->renders_in_flight == 0) {
    s->render_token.reset();
    s->render_is_trace = false;
  }
  if (outcome.cancelled && stopping_)
    outcome.error = protocol::MessageError{ErrorCode::ShuttingDown, "the daemon is shutting down"};
  else if (outcome.cancelled)
    outcome.error = protocol::MessageError{ErrorCode::Superseded, "a newer render on this connection replaced it"};
  if (outcome.cancelled) ++stats_.frames_superseded;
  transport_.queue_reply(*s, id, type_of(MessageType::Render), std::move(outcome));
  pump_renders();
}

}  // namespace envmap::server
