// Result<T>: a value or an Error, for runtime failures (bad files, bad input).
// Contract violations (a caller breaking a documented precondition) assert instead.
#pragma once

#include <string>

#include "common/expected.h"

namespace envmap {

// Why a call failed, for a caller that answers differently: a daemon refuses LimitExceeded with
// limit_exceeded and drops a Cancelled job silently, where Failed means bad input or a broken system.
// Unavailable tells "not on this machine" from "there and broken": a GL backend without its device or
// extension, which "auto" passes over without calling it a fallback (gl/context.h).
enum class ErrorKind {
  Failed,         // anything else: bad input, an invalid option, a system call that failed
  LimitExceeded,  // the work or its output would grow past a limit the caller set
  Cancelled,      // the caller's CancelToken asked the work to stop (cancel.h)
  // The caller's data, each part valid alone, makes the work impossible: an eye on a mesh vertex (its
  // reflection is undefined), a normal that vanishes under the transform. The daemon answers it as
  // the request's fault (invalid_field), not its own (internal).
  InvalidInput,
  Unavailable,  // what the work needs is not on this machine (no such device, no such extension)
};

// Error{"message"} stays a plain Failed error; the kind is set where a limit or a cancel is the cause.
struct Error {
  std::string message;  // one line, names the element at fault ("vertex 12: normal is zero")
  ErrorKind kind = ErrorKind::Failed;
};

struct Ok {};

template <class T>
using Result = Expected<T, Error>;

using Status = Result<Ok>;

inline Status ok_status() { return Ok{}; }

}  // namespace envmap
