// Notifier: what the daemon tells its service manager (sd_notify), behind an interface so tests see
// the messages. Outside systemd (no NOTIFY_SOCKET) every call is a no-op, so the daemon calls them
// unconditionally.
//
// Protocol the daemon follows (envmapd.service is Type=notify, NotifyAccess=main):
//   status("...")      during start-up steps and on state changes (shown by systemctl status)
//   ready()            once the GL context and the default scene are up, not before
//   watchdog()         from the event loop every watchdog_period() (half of WatchdogSec)
//   reloading()/ready() around a SIGHUP reload;  stopping() on SIGTERM
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"

namespace envmap::kiosk {

// The STATUS= assignment for `text`, on one line: a newline would start a new assignment in the
// notify datagram. Shared by the systemd notifier and the fake, so tests see what systemd sees.
inline std::string status_assignment(std::string_view text) {
  std::string line = "STATUS=";
  for (char c : text) line += (c == '\n' ? ' ' : c);
  return line;
}

class Notifier {
 public:
  virtual ~Notifier() = default;
  virtual void ready() = 0;
  virtual void status(std::string_view text) = 0;
  virtual void watchdog() = 0;
  virtual void reloading() = 0;
  virtual void stopping() = 0;
  // WatchdogSec as systemd passed it (WATCHDOG_USEC for this pid), or none.
  virtual std::optional<std::chrono::microseconds> watchdog_interval() const = 0;

  // How often to call watchdog(): half the interval, as sd_watchdog_enabled(3) advises.
  std::optional<std::chrono::microseconds> watchdog_period() const {
    if (auto i = watchdog_interval()) return *i / 2;
    return std::nullopt;
  }
};

// libsystemd's sd_notify. Send errors are ignored on purpose: there is nothing a daemon can do about
// them, and a watchdog that stops arriving is what systemd acts on.
std::unique_ptr<Notifier> make_systemd_notifier();

// Records each message as systemd would receive it ("READY=1", "STATUS=...", "WATCHDOG=1").
class FakeNotifier : public Notifier {
 public:
  explicit FakeNotifier(std::optional<std::chrono::microseconds> interval = std::nullopt) : interval_(interval) {}
  void ready() override { messages.emplace_back("READY=1"); }
  void status(std::string_view text) override { messages.push_back(status_assignment(text)); }
  void watchdog() override { messages.emplace_back("WATCHDOG=1"); }
  void reloading() override { messages.emplace_back("RELOADING=1"); }
  void stopping() override { messages.emplace_back("STOPPING=1"); }
  std::optional<std::chrono::microseconds> watchdog_interval() const override { return interval_; }

  std::vector<std::string> messages;

 private:
  std::optional<std::chrono::microseconds> interval_;
};

// A socket systemd passed (socket activation), with what the daemon needs to decide how to use it.
struct PassedSocket {
  int fd = -1;             // close-on-exec set; owned by the caller from here on
  int family = 0;          // AF_UNIX, AF_INET, AF_INET6 (getsockname)
  bool listening = false;  // SO_ACCEPTCONN: a listening stream socket
  std::string name;        // FileDescriptorName= ("envmapd.socket" by default)
};

// sd_listen_fds_with_names: the sockets passed to this process (none when started by hand). The
// LISTEN_* variables are unset so a child does not believe they are its own.
Result<std::vector<PassedSocket>> listen_fds();

}  // namespace envmap::kiosk
