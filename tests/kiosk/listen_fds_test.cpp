// listen_fds(): sockets passed by socket activation, set up by hand in a child and through
// systemd-socket-activate.
#include <fcntl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>

#include <gtest/gtest.h>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "common/unique_fd.h"
#include "kiosk/notifier.h"
#include "kiosk_test_support.h"

using namespace envmap::kiosk;
using envmap::UniqueFd;

namespace {

UniqueFd listening_unix_socket(const std::string& path) {
  UniqueFd s(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  if (bind(s.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || listen(s.get(), 4) != 0) return UniqueFd();
  return s;
}

}  // namespace

TEST(ListenFds, NoneWhenStartedByHand) {
  unsetenv("LISTEN_FDS");
  unsetenv("LISTEN_PID");
  auto fds = listen_fds();
  ASSERT_TRUE(fds.ok());
  EXPECT_TRUE(fds->empty());
}

TEST(ListenFds, PassedByHandInAChild) {
  const auto dir = kiosk_test::fresh_dir("listen-child");
  UniqueFd s = listening_unix_socket((dir / "s.sock").string());
  ASSERT_TRUE(s.valid());
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // What systemd does: the sockets from fd 3 on, LISTEN_PID = the service's pid.
    if (dup2(s.get(), 3) != 3) _exit(10);
    setenv("LISTEN_FDS", "1", 1);
    setenv("LISTEN_PID", std::to_string(getpid()).c_str(), 1);
    setenv("LISTEN_FDNAMES", "envmapd.socket", 1);
    auto fds = listen_fds();
    if (!fds.ok() || fds->size() != 1) _exit(11);
    const PassedSocket& p = fds->front();
    if (p.fd != 3 || p.family != AF_UNIX || !p.listening || p.name != "envmapd.socket") _exit(12);
    if (!(fcntl(3, F_GETFD) & FD_CLOEXEC)) _exit(13);
    if (getenv("LISTEN_FDS")) _exit(14);  // unset so our children do not take them
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

// Run by systemd-socket-activate from the next test; skipped in a normal run.
TEST(ListenFdsChild, Report) {
  const char* report = std::getenv("ENVMAP_LISTEN_REPORT");
  if (!report) GTEST_SKIP() << "only runs under systemd-socket-activate";
  auto fds = listen_fds();
  std::ofstream out(report);
  if (!fds.ok()) {
    out << "error " << fds.error().message << "\n";
    return;
  }
  for (const PassedSocket& p : fds.value())
    out << p.fd << " " << p.family << " " << p.listening << " " << p.name << "\n";
}

TEST(ListenFds, ThroughSystemdSocketActivate) {
  if (!kiosk_test::have_program("systemd-socket-activate")) GTEST_SKIP() << "systemd-socket-activate missing";
  const auto dir = kiosk_test::fresh_dir("listen-activate");
  const std::string sock = (dir / "activate.sock").string(), report = (dir / "report.txt").string();
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  ASSERT_GT(n, 0);
  self[n] = 0;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execlp("systemd-socket-activate", "systemd-socket-activate", "-l", sock.c_str(), "--fdname=envmapd.socket", "-E",
           ("ENVMAP_LISTEN_REPORT=" + report).c_str(), self, "--gtest_filter=ListenFdsChild.Report",
           static_cast<char*>(nullptr));
    _exit(127);
  }
  // It execs the program on the first connection.
  bool connected = false;
  for (int i = 0; i < 200 && !connected; ++i) {
    UniqueFd c(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock.c_str());
    connected = connect(c.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    if (!connected) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  ASSERT_TRUE(connected);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  std::ifstream in(report);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "3 1 1 envmapd.socket");  // fd 3, AF_UNIX, listening, named
}
