// A raytrace render on the trace thread: the CPU reference of the scene as the GL thread last
// published it (GlWorker::scene_snapshot), so the longest render the daemon knows does not hold up
// the GL renders of other clients. It polls its CancelToken on every row (a disconnect, a newer
// render of the same connection, SIGTERM stop it), and its memory is reserved before it starts.
#pragma once

#include <cstdint>
#include <functional>

#include "common/cancel.h"
#include "geometry/scene.h"
#include "server/job_outcome.h"
#include "server/memory_budget.h"

namespace envmap::server {

// `memfd_memory` pays for a memfd delivery (empty for inline); `next_sequence` numbers the frame.
JobOutcome trace_render(const Scene& scene, const RenderTask& task, const CancelToken& cancel, Reservation memfd_memory,
                        MemoryBudget& budget, const std::function<uint64_t()>& next_sequence);

}  // namespace envmap::server
