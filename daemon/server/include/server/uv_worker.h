// The UV thread's state: the daemon's one UvProvider (generator, worker pool, cache), serving both
// get_uvs and the atlas-mode renders' UV buffers, and the jobs that use it. Created and used only on
// the UV thread (work_queue.h), so none of it needs a lock. It reads the scene through the mirror
// snapshot the GL thread publishes at each scene change (SceneState::mirror_snapshot), so the next
// render's buffer is made here while the GL thread draws the current frame.
//
// Memory: a job reserves its buffer and scratch from the budget before it generates (uv_work); what
// the cache and the generator keep between jobs is one Scene reservation, measured after each job. A
// cache that would not fit the budget is emptied, and its storage given back.
#pragma once

#include <atomic>
#include <functional>
#include <memory>

#include "common/cancel.h"
#include "geometry/atlas_layout.h"
#include "geometry/uv_provider.h"
#include "protocol/messages.h"
#include "server/job_outcome.h"
#include "server/memory_budget.h"
#include "server/render_service.h"
#include "server/scene_state.h"
#include "server/work_estimates.h"

namespace envmap::server {

struct UvWorkerOptions {
  size_t cache_entries = 8;
  protocol::Limits limits;
  RenderServiceOptions render;  // the daemon's quality settings, for requests that leave them to it
};

// What the GL thread needs to know of the scene now: the mirror snapshot, and the atlas layout its
// renderer's atlas has (frames are drawn with buffers for that layout).
struct UvSceneSource {
  std::function<std::shared_ptr<const MirrorSnapshot>()> mirror;
  std::function<AtlasLayout()> atlas_layout;
};

// A render's UV buffer, made on the UV thread, for the GL thread to draw.
struct RenderUvs {
  UvLease lease;
  uint64_t geometry_generation = 0;  // the mirror it was made for
  double generate_ms = 0.0;          // 0 when it came from the cache
  Reservation work;                  // the buffer's memory while the frame is drawn
};

class UvWorker {
 public:
  UvWorker(const UvWorkerOptions& options, MemoryBudget& budget, UvSceneSource scene);

  // get_uvs (SPEC.md §5.13); `version`: the connection's (a version 2 buffer carries the
  // environment generation, as of `environment_generation`).
  JobOutcome get_uvs(const protocol::GetUvs& request, uint64_t request_id, uint32_t version,
                     uint64_t environment_generation, const CancelToken& cancel);
  // The UV buffer of an atlas-mode render (gl::mode_uses_uv_buffer), as the renderer would make it;
  // on failure the outcome to answer with.
  struct RenderUvsOrFailure {
    std::optional<RenderUvs> uvs;
    JobOutcome failure;
  };
  RenderUvsOrFailure render_uvs(const RenderTask& task, const CancelToken& cancel);

  // Any thread: buffers generated and buffers served from the cache, renders and get_uvs together.
  uint64_t generations() const { return pub_generations_.load(std::memory_order_relaxed); }
  uint64_t hits() const { return pub_hits_.load(std::memory_order_relaxed); }

 private:
  // The snapshot to work from; a new mirror empties the cache (and frees its storage).
  std::shared_ptr<const MirrorSnapshot> current_mirror();
  // After a job: the cache's and the generator's memory into the reservation, or the cache emptied.
  void measure_memory();
  // Generates `request` under work.caps, growing them and `memory` (grown_uv_work) while the buffer
  // crosses them and the budget holds the larger reservation; `with_reply`: memory holds the reply too.
  Result<UvProvider::Provided> generate_within_budget(UvRequest& request, UvWork work, Reservation& memory,
                                                      const protocol::Limits& limits, const CancelToken& cancel,
                                                      bool with_reply);

  UvWorkerOptions options_;
  MemoryBudget& budget_;
  UvSceneSource scene_;
  UvProvider provider_;
  uint64_t cached_generation_ = ~uint64_t{0};
  Reservation kept_memory_;
  protocol::UvBufferReply uv_reply_;
  std::atomic<uint64_t> pub_generations_{0}, pub_hits_{0};
};

}  // namespace envmap::server
