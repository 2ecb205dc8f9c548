// A rendered frame as its reply (SPEC.md §5.7): raw or PNG, inline or in a sealed memfd. Shared by
// the GL thread and the trace thread, so both deliver alike; the bytes are encoded where the frame
// was made, never on the event loop's thread.
//
// A raw memfd frame was read back straight into its memfd (MemfdPool): it is only sealed here. A PNG
// is known in size only once encoded: then it is checked against max_frame_bytes and, for memfd
// delivery, written into a fresh sealed memfd.
#pragma once

#include "geometry/image.h"
#include "protocol/messages.h"
#include "server/job_outcome.h"
#include "server/memfd.h"
#include "server/memory_budget.h"

namespace envmap::server {

struct FrameReplyInput {
  const RenderTask& task;
  uint64_t sequence = 0;
  protocol::FrameTiming timing{};
  uint64_t environment_generation = 0;  // sent on version 2 connections (task.version)
};

// From pixels in `image` (row 0 top, width x height of the request). `memfd_memory` pays for a memfd
// delivery (empty for inline); the image keeps its storage for the next frame.
JobOutcome frame_reply_from_image(const FrameReplyInput& in, Image& image, Reservation memfd_memory,
                                  MemoryBudget& budget);
// From a raw frame already written into `memfd`.
JobOutcome frame_reply_from_memfd(const FrameReplyInput& in, WritableMemfd memfd, Reservation memfd_memory,
                                  MemoryBudget& budget);

}  // namespace envmap::server
