// Result<T>: a value or an Error, for runtime failures (bad files, bad input).
// Contract violations (a caller breaking a documented precondition) assert instead.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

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
  Unavailable,    // what the work needs is not on this machine (no such device, no such extension)
};

// Error{"message"} stays a plain Failed error; the kind is set where a limit or a cancel is the cause.
struct Error {
  std::string message;  // one line, names the element at fault ("vertex 12: normal is zero")
  ErrorKind kind = ErrorKind::Failed;
};

struct Ok {};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}          // NOLINT: implicit by design
  Result(Error error) : state_(std::move(error)) {}      // NOLINT: implicit by design

  explicit operator bool() const { return state_.index() == 0; }
  bool ok() const { return state_.index() == 0; }

  T& value() & { assert(ok()); return std::get<0>(state_); }
  const T& value() const& { assert(ok()); return std::get<0>(state_); }
  T&& value() && { assert(ok()); return std::get<0>(std::move(state_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const { assert(!ok()); return std::get<1>(state_); }

 private:
  std::variant<T, Error> state_;
};

using Status = Result<Ok>;

inline Status ok_status() { return Ok{}; }

}  // namespace envmap
