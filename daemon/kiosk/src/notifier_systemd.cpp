#include <fcntl.h>
#include <sys/socket.h>
#include <systemd/sd-daemon.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "kiosk/notifier.h"

namespace envmap::kiosk {
namespace {

class SystemdNotifier : public Notifier {
 public:
  SystemdNotifier() {
    uint64_t usec = 0;
    // > 0 only when WATCHDOG_USEC is set for this very pid (WATCHDOG_PID), as systemd does.
    if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) interval_ = std::chrono::microseconds(usec);
  }
  void ready() override { send("READY=1"); }
  void status(std::string_view text) override { send(status_assignment(text)); }
  void watchdog() override { send("WATCHDOG=1"); }
  void reloading() override { send("RELOADING=1"); }
  void stopping() override { send("STOPPING=1"); }
  std::optional<std::chrono::microseconds> watchdog_interval() const override { return interval_; }

 private:
  static void send(const std::string& message) { (void)sd_notify(0, message.c_str()); }
  std::optional<std::chrono::microseconds> interval_;
};

}  // namespace

std::unique_ptr<Notifier> make_systemd_notifier() { return std::make_unique<SystemdNotifier>(); }

Result<std::vector<PassedSocket>> listen_fds() {
  char** names = nullptr;
  const int n = sd_listen_fds_with_names(1, &names);
  if (n < 0) return Error{std::string("socket activation: ") + std::strerror(-n)};
  std::vector<PassedSocket> out;
  for (int i = 0; i < n; ++i) {
    PassedSocket s;
    s.fd = SD_LISTEN_FDS_START + i;
    s.name = names && names[i] ? names[i] : "";
    // systemd passes them without close-on-exec (they must survive its exec); we want it.
    (void)fcntl(s.fd, F_SETFD, FD_CLOEXEC);
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    if (getsockname(s.fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) s.family = addr.ss_family;
    int accepting = 0;
    socklen_t alen = sizeof accepting;
    if (getsockopt(s.fd, SOL_SOCKET, SO_ACCEPTCONN, &accepting, &alen) == 0) s.listening = accepting != 0;
    out.push_back(std::move(s));
  }
  if (names) {
    for (int i = 0; i < n; ++i) std::free(names[i]);
    std::free(names);
  }
  return out;
}

}  // namespace envmap::kiosk
