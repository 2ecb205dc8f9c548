// Signals as events: SIGTERM, SIGINT and SIGHUP are blocked and read from a signalfd by the event
// loop, so a handler never runs in signal context and never interrupts a half-written reply. SIGPIPE
// is ignored (and every send uses MSG_NOSIGNAL as well): a peer that hangs up is a return value.
#pragma once

#include <csignal>

#include "common/result.h"
#include "common/unique_fd.h"

namespace envmap::server {

// Blocks the signals in the calling thread (call before any thread starts, so all inherit the mask)
// and returns a non-blocking, close-on-exec signalfd that reports them.
Result<UniqueFd> open_signal_fd();

// Reads one pending signal number from the signalfd; 0 when none is pending.
int read_signal(int signal_fd);

// Ignores SIGPIPE for the process.
void ignore_sigpipe();

}  // namespace envmap::server
