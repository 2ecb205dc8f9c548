#include "envmapd/client_error.h"

namespace envmapd {

std::string_view error_kind_name(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Connect: return "connect";
    case ErrorKind::Timeout: return "timeout";
    case ErrorKind::Closed: return "closed";
    case ErrorKind::Protocol: return "protocol";
    case ErrorKind::Daemon: return "daemon";
    case ErrorKind::Usage: return "usage";
  }
  return "unknown";
}

std::string Error::describe() const {
  if (kind == ErrorKind::Daemon) {
    return "daemon error " + std::to_string(static_cast<uint32_t>(code)) + " (" +
           std::string(envmap::protocol::error_code_name(code)) + "): " + message;
  }
  if (kind == ErrorKind::Protocol) return "protocol error: " + message;
  return message;
}

}  // namespace envmapd
