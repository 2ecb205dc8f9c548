// How a client call fails, and the value-or-error type every call returns.
//
// A daemon error (the `error` message of SPEC.md §5.13) is passed through untouched: its code and its
// message exactly as the daemon sent them, so a caller branches on `code` and shows `message` as is.
// Everything else is a local failure with its own kind, so a script can tell "the daemon said no"
// from "the daemon could not be reached".
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "common/expected.h"
#include "protocol/errors.h"

namespace envmapd {

enum class ErrorKind {
  Connect,   // the socket could not be connected (no daemon, wrong path, refused, connect timeout)
  Timeout,   // no answer within the request timeout
  Closed,    // the daemon closed the connection, or the socket failed mid-request
  Protocol,  // the daemon's bytes break SPEC.md (bad frame, bad reply, missing fd, wrong version)
  Daemon,    // the daemon answered with an error message: code and message are its own
  Usage,     // the call itself is wrong (a request too large to encode, an empty path)
};

struct Error {
  ErrorKind kind = ErrorKind::Protocol;
  // Daemon: the daemon's code. Protocol: the decoder's code for what was wrong with the reply.
  envmap::protocol::ErrorCode code = envmap::protocol::ErrorCode::Internal;
  uint16_t failed_type = 0;  // Daemon: the failed request's type as the daemon reported it
  std::string message;       // Daemon: verbatim; otherwise one line saying what failed

  // One line for humans: "daemon error 21 (invalid_field): render.width 0 is outside [1, 8192]",
  // "cannot connect to /run/envmapd/envmapd.sock: No such file or directory".
  std::string describe() const;
};

std::string_view error_kind_name(ErrorKind kind);  // "connect", "timeout", ...

// A value or the Error that prevented it (common/expected.h, installed with these headers).
template <class T>
using Expected = envmap::Expected<T, Error>;

// For calls whose success carries nothing (select_scene, upload_environment: the daemon's ack).
struct Done {};

}  // namespace envmapd
