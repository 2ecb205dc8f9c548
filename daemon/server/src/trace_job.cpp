#include "server/trace_job.h"

#include <algorithm>
#include <chrono>

#include "geometry/raytracer.h"
#include "server/frame_reply.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using Clock = std::chrono::steady_clock;

namespace {
uint64_t ns_between(Clock::time_point a, Clock::time_point b) {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count());
}
uint64_t mirror_triangles(const Scene& scene) {
  if (const auto* mesh = std::get_if<MirrorMesh>(&scene.mirror)) return mesh->mesh.triangle_count();
  return 0;
}
}  // namespace

JobOutcome trace_render(const Scene& scene, const RenderTask& task, const CancelToken& cancel, Reservation memfd_memory,
                        MemoryBudget& budget, const std::function<uint64_t()>& next_sequence) {
  const protocol::Render& m = task.request;
  const Clock::time_point dequeued = Clock::now();
  // The traced image and its mask, and the encoded reply (a PNG's bound, or the raw frame).
  uint64_t work = trace_bytes(m.width, m.height, mirror_triangles(scene));
  if (m.format == protocol::ImageFormat::Png)
    work += png_bound(m.width, m.height);
  else if (m.delivery == protocol::Delivery::Inline)
    work += raw_inline_frame_bytes(m.width, m.height, task.version);
  Reservation work_memory = budget.try_reserve(MemoryUse::Work, work);
  if (work_memory.empty()) return JobOutcome::failed(ErrorCode::OverBudget, budget.refusal("this ray trace", work));

  TraceOptions options;
  options.cancel = &cancel;
  // A version 3 render may supersample (SPEC.md §5.6); the handler bounded its rays already.
  if (m.quality && m.quality->reference_samples > 1)
    options.samples_per_axis = static_cast<int>(m.quality->reference_samples);
  const Clock::time_point start = Clock::now();
  Result<ReferenceImage> traced = trace_reference(scene, pose_of(m), options);
  if (!traced) {
    JobOutcome o =
        JobOutcome::failed(traced.error().kind == ErrorKind::Cancelled ? ErrorCode::Superseded : ErrorCode::Internal,
                           "raytrace: " + traced.error().message);
    o.cancelled = traced.error().kind == ErrorKind::Cancelled;
    return o;
  }
  traced->mask = {};  // only the image travels
  FrameReplyInput in{.task = task, .sequence = next_sequence(), .environment_generation = task.environment_generation};
  in.timing.queue_ns = ns_between(task.received, dequeued);
  in.timing.render_ns = ns_between(start, Clock::now());  // all of a trace is tracing
  if (m.format == protocol::ImageFormat::RawRgba8 && m.delivery == protocol::Delivery::Memfd) {
    Result<WritableMemfd> memfd = WritableMemfd::create("envmapd-frame", traced->image.rgba.size());
    if (!memfd) return JobOutcome::failed(ErrorCode::Internal, "memfd: " + memfd.error().message);
    std::copy(traced->image.rgba.begin(), traced->image.rgba.end(), memfd->bytes().begin());
    return frame_reply_from_memfd(in, std::move(memfd.value()), std::move(memfd_memory), budget);
  }
  return frame_reply_from_image(in, traced->image, std::move(memfd_memory), budget);
}

}  // namespace envmap::server
