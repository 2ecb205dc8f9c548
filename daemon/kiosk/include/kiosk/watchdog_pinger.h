// WatchdogPinger: WATCHDOG=1 at half WatchdogSec from the daemon's own event loop. Pinging from the
// loop (not a thread) is the point: a loop that hangs stops the pings and systemd restarts the daemon.
// The loop also tells whether its workers are alive (dispatch(false) drains the timer and withholds
// the ping), so a worker stuck in a GL call gets the daemon restarted too.
#pragma once

#include "common/unique_fd.h"
#include "kiosk/notifier.h"

namespace envmap::kiosk {

class WatchdogPinger {
 public:
  explicit WatchdogPinger(Notifier& notifier) : notifier_(notifier) {}
  // Arms a timerfd at notifier.watchdog_period(); without a watchdog it does nothing and fd() is -1.
  Status start();
  int fd() const { return timer_.get(); }
  // When fd() is readable: one WATCHDOG=1, however many periods passed; none when `alive` is false.
  void dispatch(bool alive = true);
  bool enabled() const { return timer_.valid(); }

 private:
  Notifier& notifier_;
  UniqueFd timer_;
};

}  // namespace envmap::kiosk
