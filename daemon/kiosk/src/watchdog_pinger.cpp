#include "kiosk/watchdog_pinger.h"

#include "kiosk/poll_set.h"

namespace envmap::kiosk {

Status WatchdogPinger::start() {
  const auto period = notifier_.watchdog_period();
  if (!period || period->count() <= 0) return ok_status();
  Result<UniqueFd> timer = make_periodic_timer(*period);
  if (!timer) return timer.error();
  timer_ = std::move(timer.value());
  notifier_.watchdog();  // the first ping at once: start-up may have used part of the interval
  return ok_status();
}

void WatchdogPinger::dispatch(bool alive) {
  if (timer_.valid() && drain_timer(timer_.get()) > 0 && alive) notifier_.watchdog();
}

}  // namespace envmap::kiosk
