#include "server/uv_worker.h"

#include <algorithm>
#include <chrono>

#include "protocol/codec.h"
#include "server/render_quality.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using Clock = std::chrono::steady_clock;

UvWorker::UvWorker(const UvWorkerOptions& options, MemoryBudget& budget, UvSceneSource scene)
    : options_(options),
      budget_(budget),
      scene_(std::move(scene)),
      // One worker per core: the same buffer for any count, and one pool for renders and get_uvs.
      provider_(0, options.cache_entries) {
  kept_memory_ = budget_.reserve_anyway(MemoryUse::Scene, 0);
}

std::shared_ptr<const MirrorSnapshot> UvWorker::current_mirror() {
  std::shared_ptr<const MirrorSnapshot> mirror = scene_.mirror();
  if (mirror->geometry_generation != cached_generation_) {
    // Nothing cached can serve another mirror: its storage, and the scratch sized for the old mesh,
    // go back rather than wait to be reused.
    provider_.release_memory();
    release_reply_storage();
    cached_generation_ = mirror->geometry_generation;
  }
  return mirror;
}

void UvWorker::release_reply_storage() {
  std::vector<protocol::UvVertex>().swap(uv_reply_.vertices);
  std::vector<uint32_t>().swap(uv_reply_.indices);
}

uint64_t UvWorker::kept_bytes() const {
  return provider_.memory_bytes() + provider_.scratch_bytes() +
         uint64_t{uv_reply_.vertices.capacity()} * sizeof(protocol::UvVertex) +
         uint64_t{uv_reply_.indices.capacity()} * sizeof(uint32_t);
}

void UvWorker::scene_changed() {
  current_mirror();
  measure_memory();
}

void UvWorker::measure_memory() {
  pub_generations_.store(provider_.generations(), std::memory_order_relaxed);
  pub_hits_.store(provider_.hits(), std::memory_order_relaxed);
  // The cache keeps its buffers only while the budget has room for them.
  if (!kept_memory_.resize(kept_bytes())) {
    provider_.clear_and_free();
    release_reply_storage();
    kept_memory_.resize_anyway(kept_bytes());
  }
}

Result<UvProvider::Provided> UvWorker::generate_within_budget(UvRequest& request, UvWork work, Reservation& memory,
                                                              const protocol::Limits& limits, const CancelToken& cancel,
                                                              bool with_reply) {
  for (;;) {
    request.limits = work.caps;
    request.limits.cancel = &cancel;
    Result<UvProvider::Provided> made = provider_.generate(request);
    if (made || made.error().kind != ErrorKind::LimitExceeded) return made;
    const std::optional<UvWork> grown = grown_uv_work(work, limits);
    if (!grown) return made;
    const uint64_t bytes = grown->reserve_bytes + (with_reply ? grown->reply_bytes : 0);
    bool fits = bytes <= uv_growth_share(budget_.total());
    if (fits && memory.empty()) {
      memory = budget_.try_reserve(MemoryUse::Work, bytes);
      fits = !memory.empty();
    } else if (fits) {
      fits = memory.resize(bytes);
    }
    if (!fits)
      return Error{made.error().message + "; the " + format_bytes(bytes) +
                       " a larger buffer needs do not fit the memory budget (" +
                       format_bytes(uv_growth_share(budget_.total())) + " per UV buffer, " +
                       format_bytes(budget_.available()) + " free)",
                   ErrorKind::LimitExceeded};
    work = *grown;
  }
}

namespace {

// A bound the request set itself (version 3's direction_error_set) is kept or refused; one that came
// from the preset or the daemon's setting gives way, so that a legal mesh whose normals make
// refinement explode (a scan with broken normals) is served unrefined rather than refused.
template <class Request>
bool refinement_is_the_requests(const Request& m) {
  return m.quality && (m.quality->flags & protocol::kQualityDirectionErrorSet) != 0;
}

bool refinement_gives_way(const Result<UvProvider::Provided>& made, const UvRequest& request, bool requests_own) {
  return !made && made.error().kind == ErrorKind::LimitExceeded && request.options.max_direction_error > 0.0f &&
         !requests_own;
}

}  // namespace

JobOutcome UvWorker::get_uvs(const protocol::GetUvs& m, uint64_t request_id, uint32_t version,
                             uint64_t environment_generation, const CancelToken& cancel) {
  const auto start = Clock::now();
  Result<ObjectTransform> transform = ObjectTransform::from_model(to_glm(m.object_transform));
  if (!transform)
    return JobOutcome::failed(ErrorCode::InvalidField, "get_uvs.object_transform: " + transform.error().message);
  UvOptions options;
  options.layout.face_size = static_cast<int>(std::min<uint32_t>(m.face_size, AtlasLayout::kMaxFaceSize + 1u));
  options.layout.gutter = static_cast<int>(std::min<uint32_t>(m.gutter, AtlasLayout::kMaxGutter + 1u));
  options.layout.arrangement = to_geometry(m.atlas_layout);
  options.cull_backfaces = m.cull_backfaces;
  if (Status v = options.layout.validate(); !v)
    return JobOutcome::failed(ErrorCode::InvalidField, "get_uvs: " + v.error().message);
  const std::shared_ptr<const MirrorSnapshot> mirror = current_mirror();
  const ResolvedUvQuality quality =
      resolve_uv_quality(m, options_.render, {.environment_in_room = mirror->environment_in_room});
  options.max_direction_error = quality.max_direction_error;
  if (quality.box_projection)
    options.box_projection = BoxProjection{mirror->room.min, mirror->room.max, mirror->room.capture_centre};
  const Mesh& mesh = *mirror->mesh;
  // A thin client's buffer covers every view: no view culling, so only unculled entries serve it.
  UvRequest request{.mesh = mesh,
                    .clusters = mirror->clusters.get(),
                    .mirror_id = mirror->geometry_generation,
                    .transform = transform.value(),
                    .eye = to_glm(m.eye),
                    .options = options,
                    .view = std::nullopt};

  // The buffer (unless cached), its scratch and the encoded reply, reserved before generating.
  const UvWork estimate = uv_work(mesh, options, options_.limits);
  UvLease cached = provider_.find(request);
  const uint64_t work = cached ? estimate.reply_bytes : estimate.reserve_bytes + estimate.reply_bytes;
  Reservation work_memory = budget_.try_reserve(MemoryUse::Work, work);
  if (work_memory.empty()) return JobOutcome::failed(ErrorCode::OverBudget, budget_.refusal("this UV buffer", work));

  const bool generated = !cached;
  UvLease lease = std::move(cached);
  if (!lease) {
    Result<UvProvider::Provided> made =
        generate_within_budget(request, estimate, work_memory, options_.limits, cancel, true);
    if (refinement_gives_way(made, request, refinement_is_the_requests(m))) {
      request.options.max_direction_error = 0.0f;
      made = generate_within_budget(request, uv_work(mesh, request.options, options_.limits), work_memory,
                                    options_.limits, cancel, true);
    }
    if (!made) {
      measure_memory();
      return outcome_of(made.error(), "get_uvs");
    }
    lease = std::move(made->lease);
  }
  measure_memory();
  const UvBuffer& b = lease.buffer();
  if (b.vertices.size() > options_.limits.max_uv_vertices || b.indices.size() > options_.limits.max_uv_indices)
    return JobOutcome::failed(ErrorCode::LimitExceeded, "the UV buffer exceeds max_uv_vertices or max_uv_indices");
  fill_uv_reply(b, m.uv_kind, uv_reply_);
  uv_reply_.counters.generate_ns =
      generated
          ? static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count())
          : 0;
  uv_reply_.environment_generation.reset();
  if (version >= 2) uv_reply_.environment_generation = environment_generation;  // v2's layout
  JobOutcome outcome;
  protocol::encode_append(uv_reply_, request_id, outcome.reply);
  uv_reply_.vertices.clear();  // the reply's copy lives in the encoded bytes now
  uv_reply_.indices.clear();
  if (outcome.reply.size() > options_.limits.max_frame_bytes)
    return JobOutcome::failed(ErrorCode::LimitExceeded,
                              "the UV buffer (" + format_bytes(outcome.reply.size()) + ") exceeds max_frame_bytes");
  outcome.reply_memory = budget_.reserve_anyway(MemoryUse::Output, outcome.reply.size());
  return outcome;
}

UvWorker::RenderUvsOrFailure UvWorker::render_uvs(const RenderTask& task, const CancelToken& cancel) {
  const protocol::Render& m = task.request;
  if (cancel.stop_requested()) return {std::nullopt, JobOutcome::stopped("render: cancelled before it started")};
  const std::shared_ptr<const MirrorSnapshot> mirror = current_mirror();
  const gl::FrameOptions frame = frame_options_for(
      m, options_.render, {.environment_in_room = mirror->environment_in_room}, mirror->topology, mirror->transform);
  const Pose pose = pose_of(m);
  const gl::FrameUvOptions wanted = gl::frame_uv_options(pose, frame, scene_.atlas_layout(), mirror->room);
  UvRequest request{.mesh = *mirror->mesh,
                    .clusters = mirror->clusters.get(),
                    .mirror_id = mirror->geometry_generation,
                    .transform = mirror->transform,
                    .eye = pose.eye,
                    .options = wanted.options,
                    .view = wanted.view};

  RenderUvs out;
  out.geometry_generation = mirror->geometry_generation;
  if (UvLease hit = provider_.find(request)) {
    out.lease = std::move(hit);
    measure_memory();
    return {std::move(out), {}};
  }
  // The buffer and its scratch, reserved before generating; held until the frame is drawn.
  const UvWork estimate = uv_work(*mirror->mesh, wanted.options, task.limits);
  out.work = budget_.try_reserve(MemoryUse::Work, estimate.reserve_bytes);
  if (out.work.empty() && estimate.reserve_bytes > 0)
    return {std::nullopt,
            JobOutcome::failed(ErrorCode::OverBudget, budget_.refusal("this render", estimate.reserve_bytes))};
  Result<UvProvider::Provided> made = generate_within_budget(request, estimate, out.work, task.limits, cancel, false);
  if (refinement_gives_way(made, request, refinement_is_the_requests(m))) {
    request.options.max_direction_error = 0.0f;
    made = generate_within_budget(request, uv_work(*mirror->mesh, request.options, task.limits), out.work, task.limits,
                                  cancel, false);
  }
  measure_memory();
  if (!made) return {std::nullopt, outcome_of(made.error(), "render")};
  out.lease = std::move(made->lease);
  out.generate_ms = made->generate_ms;
  return {std::move(out), {}};
}

}  // namespace envmap::server
