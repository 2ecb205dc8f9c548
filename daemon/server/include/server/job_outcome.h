// What a job sends back to the event loop for a request: the reply already encoded (so a large frame
// or UV buffer is never copied or encoded on the loop's thread), or the error to answer with. The
// loop only queues it on the connection, or drops it when the connection has gone.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "common/result.h"

#include "common/unique_fd.h"
#include "protocol/errors.h"
#include "protocol/limits.h"
#include "protocol/messages.h"
#include "server/memory_budget.h"

namespace envmap::server {

struct JobOutcome {
  std::optional<protocol::MessageError> error;  // set: answer this instead of `reply`
  std::vector<uint8_t> reply;                   // one whole encoded frame
  UniqueFd fd;                                  // travels with `reply` (a memfd frame)
  Reservation reply_memory;                     // Output: `reply`'s bytes, until they are sent
  Reservation memfd_memory;                     // Memfd: until the client releases the frame (SPEC.md §6)
  uint64_t frame_sequence = 0;                  // a frame reply's sequence
  bool cancelled = false;                       // the job stopped on its CancelToken

  static JobOutcome failed(protocol::ErrorCode code, std::string detail) {
    JobOutcome o;
    o.error = protocol::MessageError{code, std::move(detail)};
    return o;
  }
  // The job stopped on its token (the loop then says why: superseded, or shutting down).
  static JobOutcome stopped(std::string detail) {
    JobOutcome o = failed(protocol::ErrorCode::Superseded, std::move(detail));
    o.cancelled = true;
    return o;
  }
};

// A failure of the libraries during `what`, as the protocol says it: a limit, a cancellation (marked
// cancelled), the request's own input (an eye on a vertex: invalid_field), or the rest (internal).
JobOutcome outcome_of(const Error& e, std::string_view what);

// A render as the GL or trace thread gets it: the request (the kiosk pose already applied), when it
// arrived, and the connection's limits.
struct RenderTask {
  uint64_t request_id = 0;
  protocol::Render request;
  std::chrono::steady_clock::time_point received;
  protocol::Limits limits;
  uint32_t version = protocol::kMinProtocolVersion;  // the connection's: the reply's layout
  uint64_t environment_generation = 0;               // as of dispatch (what a trace's scene snapshot shows)
};

}  // namespace envmap::server
