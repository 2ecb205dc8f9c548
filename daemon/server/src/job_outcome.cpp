#include "server/job_outcome.h"

#include <string>

namespace envmap::server {

using protocol::ErrorCode;

JobOutcome outcome_of(const Error& e, std::string_view what) {
  if (e.kind == ErrorKind::Cancelled) return JobOutcome::stopped(std::string(what) + ": cancelled");
  if (e.kind == ErrorKind::LimitExceeded)
    return JobOutcome::failed(ErrorCode::LimitExceeded, std::string(what) + ": " + e.message);
  // The request's pose and the scene's mesh together (an eye on a vertex): the client's to change.
  if (e.kind == ErrorKind::InvalidInput)
    return JobOutcome::failed(ErrorCode::InvalidField, std::string(what) + ": " + e.message);
  return JobOutcome::failed(ErrorCode::Internal, std::string(what) + ": " + e.message);
}

}  // namespace envmap::server
