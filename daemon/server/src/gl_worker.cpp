#include "server/gl_worker.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/log.h"
#include "protocol/codec.h"
#include "server/atlas_job.h"
#include "server/frame_reply.h"
#include "server/mesh_table.h"
#include "server/render_quality.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using Clock = GlWorker::Clock;

using protocol::ErrorCode;

namespace {

// A frame image kept between renders up to this size; a larger one is given back after its render,
// so one 8192x8192 request does not keep 256 MiB for good.
constexpr size_t kKeptFrameBytes = size_t{16} << 20;

uint64_t ns_between(Clock::time_point a, Clock::time_point b) {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count());
}
uint64_t ms_to_ns(double ms) { return ms > 0.0 ? static_cast<uint64_t>(std::llround(ms * 1e6)) : 0; }

// The protocol's split of a render that took `render_total_ns`, from the renderer's own timings.
// uv_ns is the CPU's texture coordinates: the UV buffer of the atlas modes (0 when it was reused) and
// the per-vertex reflections that cubemap-vertex looks the cube map up with. The sphere map's CPU
// rebuild is a texture, not coordinates: it stays in render_ns with the draw. render_ns is the rest
// of the render (scene upload, draw, glFinish), so the three add up to the render's whole time.
void split_render_time(uint64_t render_total_ns, gl::RenderMode mode, const gl::FrameTimings& t,
                       protocol::FrameTiming& out) {
  const bool cpu_is_coordinates =
      mode == gl::RenderMode::Atlas || mode == gl::RenderMode::AtlasProj || mode == gl::RenderMode::CubemapVertex;
  out.uv_ns = cpu_is_coordinates ? ms_to_ns(t.cpu_ms) : 0;
  out.readback_ns = ms_to_ns(t.readback_ms);
  const uint64_t measured = out.uv_ns + out.readback_ns;
  out.render_ns = render_total_ns > measured ? render_total_ns - measured : 0;
}

uint64_t uv_buffer_capacity_bytes(const UvBuffer& b) {
  return uint64_t{b.vertices.capacity()} * sizeof(UvVertex) + uint64_t{b.indices.capacity()} * sizeof(uint32_t);
}

}  // namespace

Result<std::unique_ptr<GlWorker>> GlWorker::create(const GlWorkerOptions& options, MemoryBudget& budget) {
  Result<std::unique_ptr<RenderService>> service = RenderService::create(options.render);
  if (!service) return service.error();
  return std::unique_ptr<GlWorker>(new GlWorker(std::move(service.value()), options, budget));
}

GlWorker::GlWorker(std::unique_ptr<RenderService> service, const GlWorkerOptions& options, MemoryBudget& budget)
    : service_(std::move(service)),
      options_(options),
      budget_(budget),
      scene_(options.scene),
      has_gl_(service_->has_gl()),
      deferred_readback_(service_->deferred_readback()),
      backend_name_(service_->backend_name()),
      describe_(service_->describe()),
      backend_selection_(service_->backend_selection()) {
  scene_memory_ = budget_.reserve_anyway(MemoryUse::Scene, 0);
}

Status GlWorker::load_scene(const std::optional<protocol::SelectScene>& configured) {
  finish_readbacks();  // no frame waits behind a job that is not a render
  Status s = scene_.load_default();
  if (s && configured)
    if (auto err = scene_.select(*configured, nullptr, options_.limits)) s = Error{"[scene]: " + err->detail};
  scene_changed();
  return s;
}

uint64_t GlWorker::footprint() const {
  const uint64_t face = scene_.faces()[0].width > 0 ? static_cast<uint64_t>(scene_.faces()[0].width) : 0;
  uint64_t bytes = scene_bytes(mesh_bytes(scene_.mesh()), face);
  // The mirror's clusters, as built (scattered meshes make more of them than scene_bytes assumes):
  // one set, which the scene and the renderer share.
  if (const MeshClusters* c = scene_.mirror_clusters()) bytes += uint64_t{c->bytes()};
  // The last frame's UV buffer, which the renderer holds (the UV thread's cache may have let it go),
  // and the renderer's own generator's scratch (a frame whose buffer came too late to draw).
  if (const UvBuffer* b = service_->last_uv_buffer()) bytes += uv_buffer_capacity_bytes(*b);
  bytes += service_->own_uv_bytes();
  bytes += frame_.rgba.capacity();
  bytes += service_->readback_bytes();  // pixel buffers of deferred readbacks, busy or kept
  bytes += service_->target_bytes();    // the offscreen targets, the supersampled one included
  return bytes;
}

void GlWorker::scene_changed() {
  {
    auto snapshot = std::make_shared<const Scene>(scene_.scene());
    auto mirror = std::make_shared<const MirrorSnapshot>(scene_.mirror_snapshot());
    std::lock_guard lock(snapshot_mutex_);
    snapshot_ = std::move(snapshot);
    mirror_snapshot_ = std::move(mirror);
  }
  has_room_.store(scene_.has_room(), std::memory_order_release);
  environment_generation_.store(scene_.environment_generation(), std::memory_order_release);
  face_width_.store(scene_.faces()[0].width, std::memory_order_release);
  // The renderer lets go of the old mirror now, so that the footprint (and RSS) drops with it; a
  // failure is the next render's to report, which tries again.
  if (Status s = service_->sync_mirror(scene_); !s) log_warning("uploading the new mirror: " + s.error().message);
  scene_memory_.resize_anyway(footprint());
  publish_counters();
  notify_changes();
}

void GlWorker::notify_changes() {
  std::vector<protocol::Event> events;
  if (const uint64_t g = scene_.environment_generation(); g != notified_environment_) {
    const SceneState::EnvironmentChanges changes = scene_.environment_changes_since(notified_environment_);
    uint32_t faces = changes.whole ? protocol::kAllFaces : static_cast<uint32_t>(changes.faces.to_ulong());
    if (faces == 0) faces = protocol::kAllFaces;  // a new generation always changed something
    events.push_back(protocol::Event{.kind = protocol::EventKind::EnvironmentChanged, .faces = faces, .generation = g});
    notified_environment_ = g;
  }
  if (const uint64_t g = scene_.geometry_generation(); g != notified_geometry_) {
    events.push_back(protocol::Event{.kind = protocol::EventKind::SceneChanged, .generation = g});
    notified_geometry_ = g;
  }
  if (!events.empty() && change_listener_) change_listener_(std::move(events));
}

void GlWorker::publish_counters() {
  pub_uv_generated_.store(service_->uv_generations(), std::memory_order_relaxed);
  pub_env_full_.store(service_->environment_full_uploads(), std::memory_order_relaxed);
  pub_env_faces_.store(service_->environment_face_uploads(), std::memory_order_relaxed);
}

GlWorker::Counters GlWorker::counters() const {
  return Counters{.frames_rendered = frames_rendered_.load(std::memory_order_relaxed),
                  .uv_buffers_generated = pub_uv_generated_.load(std::memory_order_relaxed),
                  .environment_full_uploads = pub_env_full_.load(std::memory_order_relaxed),
                  .environment_face_uploads = pub_env_faces_.load(std::memory_order_relaxed)};
}

std::shared_ptr<const Scene> GlWorker::scene_snapshot() const {
  std::lock_guard lock(snapshot_mutex_);
  return snapshot_;
}

std::shared_ptr<const MirrorSnapshot> GlWorker::mirror_snapshot() const {
  std::lock_guard lock(snapshot_mutex_);
  return mirror_snapshot_;
}

void GlWorker::render(const RenderTask& task, const CancelToken& cancel, Reservation memfd,
                      std::optional<RenderUvs> uvs, RenderAnswer answer) {
  std::optional<JobOutcome> now = start_render(task, cancel, std::move(memfd), std::move(uvs), answer);
  if (!now) {
    // In readback: the frames started before it are read now, while its copy runs.
    while (in_readback_.size() > 1) finish_oldest_readback();
    return;
  }
  // Answered at once, but after the frames in readback started before it.
  finish_readbacks();
  answer(std::move(*now));
}

void GlWorker::finish_readbacks() {
  while (!in_readback_.empty()) finish_oldest_readback();
}

std::optional<JobOutcome> GlWorker::start_render(const RenderTask& task, const CancelToken& cancel, Reservation memfd,
                                                 std::optional<RenderUvs> uvs, const RenderAnswer& answer) {
  const protocol::Render& m = task.request;
  if (cancel.stop_requested()) return JobOutcome::stopped("render: cancelled before it started");
  const Clock::time_point dequeued = Clock::now();
  gl::FrameOptions frame = frame_options_for(m, options_.render, {.environment_in_room = scene_.environment_in_room()},
                                             scene_.mirror_topology(), scene_.transform());
  const Pose pose = pose_of(m);
  const bool raw_memfd = m.format == protocol::ImageFormat::RawRgba8 && m.delivery == protocol::Delivery::Memfd;
  // The UV thread's buffer, when it was made for this mirror (a select_scene may have come between).
  const bool brought = uvs && uvs->lease && uvs->geometry_generation == scene_.geometry_generation();
  if (brought) frame.uv_buffer = &uvs->lease;
  const bool deferred = deferred_readback_;

  // The work's memory, before any of it is spent: the frame image (unless it is read back straight
  // into its memfd), the pixel buffer of a deferred readback, the encoded reply, and the UV buffer
  // of an atlas mode that did not bring one.
  const uint64_t pixels = uint64_t{m.width} * m.height * 4;
  uint64_t work = deferred ? pixels : 0;
  if (!raw_memfd) work += pixels > frame_.rgba.capacity() ? pixels : 0;
  if (m.format == protocol::ImageFormat::Png)
    work += png_bound(m.width, m.height) * (m.delivery == protocol::Delivery::Memfd ? 2 : 1);
  else if (!raw_memfd)
    work += raw_inline_frame_bytes(m.width, m.height, task.version);
  if (gl::mode_uses_uv_buffer(frame.mode)) {
    UvOptions estimated = frame.uv;  // the renderer draws with the daemon's atlas layout
    estimated.layout = atlas_layout();
    const UvWork uv = uv_work(scene_.mesh(), estimated, task.limits);
    if (!brought) work += uv.reserve_bytes;
    frame.uv_limits = uv.caps;  // should the renderer have to make the buffer after all
  }
  // A supersampled frame's larger target, where the renderer does not hold one of that size yet
  // (the one it keeps counts in the scene's footprint from then on).
  if (const uint64_t samples = supersampled_target_bytes(m.width, m.height, frame.samples_per_axis);
      samples > service_->supersampled_target_bytes())
    work += samples;
  frame.uv_limits.cancel = &cancel;
  Reservation work_memory = budget_.try_reserve(MemoryUse::Work, work);
  if (work_memory.empty() && work > 0)
    return JobOutcome::failed(ErrorCode::OverBudget, budget_.refusal("this render", work));

  std::optional<WritableMemfd> target;
  if (raw_memfd) {
    Result<WritableMemfd> taken = service_->take_frame_memfd(pixels);
    if (!taken) return JobOutcome::failed(ErrorCode::Internal, "memfd: " + taken.error().message);
    target.emplace(std::move(taken.value()));
  }
  InReadback r{.task = task,
               .mode = frame.mode,
               .memfd = std::move(memfd),
               .work = std::move(work_memory),
               .target = std::move(target),
               .ticket = {},
               .dequeued = dequeued,
               .start = Clock::now(),
               .uv_stage_ms = brought ? std::optional<double>(uvs->generate_ms) : std::nullopt,
               .answer = answer,
               .environment_generation = scene_.environment_generation()};
  if (deferred) {
    Result<gl::Renderer::FrameTicket> started = service_->start_frame(scene_, pose, frame);
    publish_counters();
    if (!started) return render_failed(started.error());
    r.ticket = started.value();
    r.start_ns = ns_between(r.start, Clock::now());
    in_readback_.push_back(std::move(r));
    scene_memory_.resize_anyway(footprint());
    return std::nullopt;
  }
  const Status rendered = r.target ? service_->render_into(scene_, pose, frame, r.target->bytes())
                                   : service_->render(scene_, pose, frame, frame_);
  publish_counters();
  if (!rendered) return render_failed(rendered.error());
  r.start_ns = ns_between(r.start, Clock::now());
  return frame_reply(r);
}

void GlWorker::finish_oldest_readback() {
  InReadback r = std::move(in_readback_.front());
  in_readback_.pop_front();
  const Clock::time_point finish_start = Clock::now();
  const protocol::Render& m = r.task.request;
  if (!r.target && (frame_.width != static_cast<int>(m.width) || frame_.height != static_cast<int>(m.height)))
    frame_ = Image(static_cast<int>(m.width), static_cast<int>(m.height));
  const Status read = service_->finish_frame(r.ticket, r.target ? r.target->bytes() : std::span<uint8_t>(frame_.rgba));
  r.finish_ns = ns_between(finish_start, Clock::now());
  JobOutcome outcome = read ? frame_reply(r) : render_failed(read.error());
  r.answer(std::move(outcome));
}

JobOutcome GlWorker::render_failed(const Error& error) {
  if (error.kind == ErrorKind::Failed) log_warning("render failed: " + error.message);
  JobOutcome o = outcome_of(error, "render");
  scene_memory_.resize_anyway(footprint());
  return o;
}

JobOutcome GlWorker::frame_reply(InReadback& r) {
  FrameReplyInput in{
      .task = r.task, .sequence = next_frame_sequence(), .environment_generation = r.environment_generation};
  gl::FrameTimings timings = service_->last_timings();
  if (r.uv_stage_ms) timings.cpu_ms = *r.uv_stage_ms;  // made on the UV thread, before this frame's turn here
  // The queue is the wait for the GL thread, the UV thread's work aside.
  const uint64_t waited = ns_between(r.task.received, r.dequeued);
  const uint64_t uv_stage = r.uv_stage_ms ? ms_to_ns(*r.uv_stage_ms) : 0;
  in.timing.queue_ns = waited > uv_stage ? waited - uv_stage : 0;
  // A deferred frame's time is its two turns on the GL thread, not the next frame's draw between them.
  split_render_time(r.start_ns + r.finish_ns + uv_stage, r.mode, timings, in.timing);
  JobOutcome outcome = r.target ? frame_reply_from_memfd(in, std::move(*r.target), std::move(r.memfd), budget_)
                                : frame_reply_from_image(in, frame_, std::move(r.memfd), budget_);
  r.work = Reservation{};
  if (frame_.rgba.capacity() > kKeptFrameBytes) frame_ = Image{};
  // A supersampled target larger than any preset's is a request's own: not kept for the next frame.
  if (service_->supersampled_target_bytes() > kMaxPresetSupersampledBytes) service_->release_supersampled_target();
  scene_memory_.resize_anyway(footprint());
  return outcome;
}

AtlasLayout GlWorker::atlas_layout() const {
  return daemon_atlas_layout(options_.render, face_width_.load(std::memory_order_acquire));
}

JobOutcome GlWorker::get_atlas(const protocol::GetAtlas& request, uint64_t request_id, Reservation memfd) {
  finish_readbacks();
  AtlasJob job{.request = request,
               .request_id = request_id,
               .limits = options_.limits,
               .environment_generation = scene_.environment_generation()};
  if (request.delivery == protocol::Delivery::Memfd)
    job.memfd_sequence = protocol::kAtlasSequenceBase + ++atlas_memfds_;
  return atlas_reply(job, scene_.faces(), daemon_atlas_layout(options_.render, scene_.faces()[0].width),
                     std::move(memfd), budget_);
}

std::optional<protocol::MessageError> GlWorker::select(const protocol::SelectScene& request,
                                                       std::shared_ptr<const Mesh> uploaded) {
  finish_readbacks();
  // The new scene's mirror and faces exist beside the old ones until the switch.
  const uint64_t mesh = uploaded ? mesh_bytes(*uploaded) : builtin_mesh_bytes(builtin_triangles(request.object));
  const uint64_t wanted = scene_bytes(mesh, static_cast<uint64_t>(options_.scene.face_size));
  Reservation transition = budget_.try_reserve(MemoryUse::Work, wanted);
  if (transition.empty())
    return protocol::MessageError{ErrorCode::OverBudget, budget_.refusal("the new scene", wanted)};
  auto err = scene_.select(request, uploaded.get(), options_.limits);
  scene_changed();
  return err;
}

std::optional<protocol::MessageError> GlWorker::set_environment(gl::CubeFaces faces) {
  finish_readbacks();
  auto err = scene_.set_environment(std::move(faces));
  scene_changed();
  return err;
}

void GlWorker::camera_frame(kiosk::CameraFaceFeeder& camera) {
  finish_readbacks();
  // The camera writes into a copy of the scene's faces, refreshed whenever something else (a
  // client's upload_environment, a reload) replaced the environment.
  if (camera_faces_generation_ != scene_.environment_generation()) {
    camera_faces_ = scene_.faces();
    camera_faces_generation_ = scene_.environment_generation();
  }
  Result<kiosk::FaceMask> changed = camera.dispatch(camera_faces_);
  if (!changed) {
    log_warning("camera: " + changed.error().message);
    return;
  }
  if (changed->none()) return;
  // Only the changed faces go in: the next render re-uploads just them (RenderService::sync).
  if (Status s = scene_.update_faces(camera_faces_, changed.value()); !s) {
    log_warning("camera: " + s.error().message);
    return;
  }
  camera_faces_generation_ = scene_.environment_generation();
  scene_changed();
  log_debug("camera: refreshed " + std::to_string(changed->count()) + " face(s)");
}

void GlWorker::note_used_faces(kiosk::CameraFaceFeeder& camera, bool all) {
  // An atlas-mode frame drew from its UV buffer's faces; any other mode may sample every face.
  kiosk::FaceMask used;
  const UvBuffer* uv = service_->last_uv_buffer();
  if (!all && uv)
    used = kiosk::used_faces(*uv);
  else
    used.set();
  camera.set_used_faces(used);
}

}  // namespace envmap::server
