// A GL backend fallback is loud (a fresh install whose egl-surfaceless fails must not go on with
// OSMesa unnoticed): the binary asked for egl-gbm with fallback on, on a machine without
// a render node, logs a warning at warning priority naming egl-gbm and why, says it in its STATUS=
// line, and tells version 2 clients in hello_reply (version 1's layout is untouched), and envmapctl
// shows it. Asked for a backend that works, none of that appears. Skips where GL is missing, and the
// fallback case where this machine has a working egl-gbm (a GPU).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "daemon_process.h"
#include "kiosk_process.h"
#include "notify_harness.h"
#include "test_client.h"

namespace envmap::server {
namespace {

using testing::contains;
using testing::TestClient;
namespace p = protocol;
using namespace std::chrono_literals;

// The daemon with `backend_args`, its notify socket read by the test, the journal's priority prefixes
// on (JOURNAL_STREAM), so a warning's priority is on its line.
class Daemon {
 public:
  explicit Daemon(std::vector<std::string> backend_args, std::vector<std::pair<std::string, std::string>> env = {})
      : socket_(dir_.file("s.sock")), process_(args(std::move(backend_args)), with_notify(std::move(env))) {
    process_.start();
  }
  // False when it did not get ready (no GL here at all): the caller skips.
  bool ready() { return notify_.wait_for("READY=1") && notify_.wait_for("STATUS=ready", 10000ms); }
  std::string status() const {  // the last STATUS= text
    std::string last;
    for (const std::string& m : notify_.messages)
      if (size_t at = m.find("STATUS="); at != std::string::npos) last = m.substr(at + 7, m.find('\n', at) - at - 7);
    return last;
  }
  std::string log() const { return process_.output(); }
  const std::string& socket() const { return socket_; }

  // hello offering `max_version`; the reply and its body length.
  std::optional<p::HelloReply> hello(uint32_t max_version, uint32_t* body_length = nullptr) const {
    std::optional<TestClient> c = TestClient::connect(socket_);
    if (!c || !c->send(p::Hello{.min_version = 1, .max_version = max_version, .client_name = "fallback test"}, 1))
      return std::nullopt;
    testing::Received raw;
    std::optional<p::HelloReply> reply = c->expect<p::HelloReply>(1, &raw);
    if (body_length) *body_length = raw.header.body_length;
    return reply;
  }

  // envmapctl's stdout (stderr with it after a "--stderr--" line) for `command`.
  std::string envmapctl(const std::string& command) const {
    const std::string err = dir_.file("ctl.err");
    const std::string line = std::string(ENVMAPCTL_BINARY) + " --socket " + socket_ + " " + command + " 2>" + err;
    std::string out;
    if (FILE* f = ::popen(line.c_str(), "r")) {
      char buf[4096];
      for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
      ::pclose(f);
    }
    return out + "--stderr--\n" + envmap::test::read_text_file(err);
  }

 private:
  std::vector<std::pair<std::string, std::string>> with_notify(
      std::vector<std::pair<std::string, std::string>> env) const {
    env.emplace_back("NOTIFY_SOCKET", notify_.path());
    env.emplace_back("JOURNAL_STREAM", "0:0");
    return env;
  }
  std::vector<std::string> args(std::vector<std::string> backend_args) const {
    std::vector<std::string> a = {testing::envmapd_binary(), "--face-size", "32", "--socket", socket_};
    a.insert(a.end(), backend_args.begin(), backend_args.end());
    return a;
  }
  testing::TempDir dir_;
  testing::NotifyHarness notify_;
  std::string socket_;
  testing::KioskProcess process_;
};

TEST(EnvmapdBackendFallback, FallbackIsLoggedInTheStatusAndInHelloReply) {
  Daemon d({"--backend", "egl-gbm", "--backend-fallback"});
  if (!d.ready()) GTEST_SKIP() << "the daemon did not come up (no GL?): " << d.log();
  std::optional<p::HelloReply> v2 = d.hello(2);
  ASSERT_TRUE(v2) << d.log();
  if (v2->capabilities.active_backend == p::Backend::EglGbm)
    GTEST_SKIP() << "egl-gbm works here (a GPU): no fallback to see";

  // The log: one warning, journal priority 4, naming what was asked for, what runs, and egl-gbm's error.
  const std::string log = d.log();
  const size_t at = log.find("<4>GL backend fallback: asked for egl-gbm, running ");
  ASSERT_NE(at, std::string::npos) << log;
  const std::string warning = log.substr(at, log.find('\n', at) - at);
  EXPECT_TRUE(contains(warning, "after: egl-gbm: ")) << warning;

  // STATUS= says it for as long as the daemon runs.
  const std::string status = d.status();
  EXPECT_EQ(status.rfind("ready; GL backend fallback: asked for egl-gbm, running ", 0), 0u) << status;
  EXPECT_TRUE(contains(status, "egl-gbm: ")) << status;

  // Version 2: egl-gbm requested, another one active, the reason naming egl-gbm.
  EXPECT_EQ(v2->capabilities.requested_backend, p::BackendRequest::EglGbm);
  EXPECT_NE(v2->capabilities.active_backend, p::Backend::EglGbm);
  EXPECT_EQ(v2->capabilities.backend_fallback_reason.rfind("egl-gbm: ", 0), 0u)
      << v2->capabilities.backend_fallback_reason;
  EXPECT_TRUE(contains(status, v2->capabilities.backend_fallback_reason))
      << "the same reason in the status and on the wire";

  // Version 1: the old layout, byte for byte (64 + tails; nothing of the fallback).
  uint32_t v1_length = 0;
  std::optional<p::HelloReply> v1 = d.hello(1, &v1_length);
  ASSERT_TRUE(v1);
  EXPECT_EQ(v1->version, 1u);
  EXPECT_EQ(v1->capabilities.requested_backend, p::BackendRequest::Auto);
  EXPECT_TRUE(v1->capabilities.backend_fallback_reason.empty());
  p::HelloReply v2_as_v1 = *v2;
  v2_as_v1.version = 1;
  v2_as_v1.capabilities.requested_backend = p::BackendRequest::Auto;
  v2_as_v1.capabilities.backend_fallback_reason.clear();
  EXPECT_EQ(*v1, v2_as_v1) << "the same reply less the version 2 fields";
  EXPECT_EQ(v1_length, p::encode(*v1, 1).size() - p::kHeaderSize);

  // envmapctl: info names both and the reason; stats adds "backend_fallback 1" and warns on stderr.
  const std::string active(p::backend_name(v2->capabilities.active_backend));
  const std::string info = d.envmapctl("info");
  EXPECT_TRUE(contains(info, "active_backend " + active + "\n")) << info;
  EXPECT_TRUE(contains(info, "requested_backend egl-gbm\n")) << info;
  EXPECT_TRUE(contains(info, "backend_fallback " + v2->capabilities.backend_fallback_reason + "\n")) << info;
  const std::string stats = d.envmapctl("stats");
  EXPECT_TRUE(contains(stats, "\nbackend_fallback 1\n")) << stats;
  EXPECT_TRUE(contains(
      stats,
      "--stderr--\nenvmapctl: warning: the daemon's GL backend is a fallback: asked for egl-gbm, running " + active))
      << stats;
}

TEST(EnvmapdBackendFallback, TheBackendAskedForRunningIsNoFallback) {
  Daemon d({"--backend", "egl-surfaceless", "--backend-fallback"});
  if (!d.ready()) GTEST_SKIP() << "the daemon did not come up (no GL?): " << d.log();
  std::optional<p::HelloReply> v2 = d.hello(2);
  ASSERT_TRUE(v2) << d.log();
  ASSERT_EQ(v2->capabilities.active_backend, p::Backend::EglSurfaceless) << d.log();
  EXPECT_EQ(v2->capabilities.requested_backend, p::BackendRequest::EglSurfaceless);
  EXPECT_EQ(v2->capabilities.backend_fallback_reason, "");
  EXPECT_FALSE(contains(d.log(), "fallback")) << d.log();
  EXPECT_EQ(d.status(), "ready");
  const std::string info = d.envmapctl("info");
  EXPECT_TRUE(contains(info, "requested_backend egl-surfaceless\nbackend_fallback none\n")) << info;
  const std::string stats = d.envmapctl("stats");
  EXPECT_TRUE(contains(stats, "\nbackend_fallback 0\n--stderr--\n")) << "no warning: " << stats;
}

// A fresh install without Mesa's EGL driver: auto, the driver missing (LIBGL_DRIVERS_PATH leads
// nowhere), so egl-surfaceless is there but fails, and OSMesa (which loads no DRI driver) renders
// instead.
TEST(EnvmapdBackendFallback, AutoEndingOnOsmesaAfterEglSurfacelessFailedIsAFallback) {
  Daemon d({}, {{"LIBGL_DRIVERS_PATH", "/nonexistent-envmapd-test"}});
  if (!d.ready()) GTEST_SKIP() << "no backend without the DRI drivers (OSMesa not built?): " << d.log();
  std::optional<p::HelloReply> v2 = d.hello(2);
  ASSERT_TRUE(v2) << d.log();
  if (v2->capabilities.active_backend != p::Backend::OsMesa)
    GTEST_SKIP() << "an EGL backend works without the DRI drivers here";
  EXPECT_EQ(v2->capabilities.requested_backend, p::BackendRequest::Auto);
  const std::string& reason = v2->capabilities.backend_fallback_reason;
  EXPECT_TRUE(contains(reason, "egl-surfaceless: ")) << reason;
  EXPECT_TRUE(contains(d.log(), "<4>GL backend fallback: asked for auto, running osmesa after: ")) << d.log();
  EXPECT_EQ(d.status().rfind("ready; GL backend fallback: asked for auto, running osmesa", 0), 0u) << d.status();
}

// Without GL at all nothing falls back: "none" is what was asked for.
TEST(EnvmapdBackendFallback, BackendNoneIsRequestedNone) {
  Daemon d({"--backend", "none"});
  ASSERT_TRUE(d.ready()) << d.log();
  std::optional<p::HelloReply> v2 = d.hello(2);
  ASSERT_TRUE(v2) << d.log();
  EXPECT_EQ(v2->capabilities.requested_backend, p::BackendRequest::None);
  EXPECT_EQ(v2->capabilities.backend_fallback_reason, "");
  EXPECT_EQ(d.status(), "ready");
}

}  // namespace
}  // namespace envmap::server
