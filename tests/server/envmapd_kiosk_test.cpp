// envmapd as a kiosk runs it: the configuration file, --check-config, the service
// manager's notify protocol and socket activation, through the binary; GPIO actions and camera faces
// through the fakes, in-process on the real Server and event loop (Server::step drives it from the
// test's thread, so the fakes need no locking).
#include <dirent.h>
#include <gtest/gtest.h>
#include <sys/ptrace.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>

#include <fstream>

#include "daemon_process.h"
#include "kiosk/fake_camera_source.h"
#include "kiosk/fake_gpio_backend.h"
#include "kiosk_process.h"
#include "notify_harness.h"
#include "server/server.h"

namespace envmap::server {
namespace {

using testing::contains;
using testing::KioskProcess;
using testing::NotifyHarness;
using testing::TempDir;
using testing::TestClient;
namespace p = protocol;
using namespace std::chrono_literals;

std::string write_file(const TempDir& dir, const std::string& name, const std::string& text) {
  const std::string path = dir.file(name);
  std::ofstream(path) << text;
  return path;
}

std::string source_dir() { return ENVMAP_SOURCE_DIR; }

// ---- The binary -------------------------------------------------------------------------------

TEST(EnvmapdConfig, FileSetsSocketPathAndFaceSize) {
  TempDir dir;
  const std::string sock = dir.file("from-config.sock");
  const std::string path = write_file(dir, "envmapd.toml",
                                      "[sockets]\nunix_path = \"" + sock +
                                          "\"\nmode = 0o600\ngroup = \"\"\n"
                                          "[gl]\nbackend = \"none\"\n[scene]\nenvironment_face_size = 24\n");
  KioskProcess d({testing::envmapd_binary(), "--config", path, "--set", "atlas.gutter=3"});
  d.start();
  std::optional<TestClient> c;
  for (int i = 0; i < 3000 && !c && d.running(); ++i) {
    c = TestClient::connect(sock);
    if (!c) std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(c) << d.output();
  ASSERT_TRUE(c->hello());
  ASSERT_TRUE(c->send(p::Ping{.payload = 7}, 2));
  EXPECT_TRUE(c->expect<p::Pong>(2));
  struct stat st {};
  ASSERT_EQ(::stat(sock.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "[sockets] mode";
  EXPECT_EQ(d.stop(SIGTERM), std::optional<int>(0));
  EXPECT_TRUE(contains(d.output(), "environment faces 24x24")) << d.output();
  EXPECT_TRUE(contains(d.output(), "atlas gutter 3")) << "--set overrides the file: " << d.output();
}

TEST(EnvmapdConfig, FlagsOverrideTheFile) {
  TempDir dir;
  const std::string flag_sock = dir.file("flag.sock");
  const std::string path =
      write_file(dir, "envmapd.toml",
                 "[sockets]\nunix_path = \"" + dir.file("file.sock") + "\"\ngroup = \"\"\n[gl]\nbackend = \"none\"\n");
  KioskProcess d({testing::envmapd_binary(), "--config", path, "--socket", flag_sock, "--face-size", "20"});
  d.start();
  bool up = false;
  for (int i = 0; i < 3000 && !up && d.running(); ++i) {
    up = TestClient::connect(flag_sock).has_value();
    if (!up) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(up) << d.output();
  EXPECT_FALSE(TestClient::connect(dir.file("file.sock")));
  EXPECT_EQ(d.stop(SIGTERM), std::optional<int>(0));
  EXPECT_TRUE(contains(d.output(), "environment faces 20x20")) << d.output();
}

TEST(EnvmapdConfig, BadConfigExitsOneNamingKeyAndLine) {
  TempDir dir;
  const std::string path = write_file(dir, "bad.toml", "[atlas]\nface_size = \"big\"\n");
  KioskProcess d({testing::envmapd_binary(), "--config", path, "--backend", "none", "--socket", dir.file("s.sock")});
  EXPECT_EQ(d.run(), std::optional<int>(1));
  const std::string out = d.output();
  EXPECT_TRUE(contains(out, "bad.toml:2:")) << out;
  EXPECT_TRUE(contains(out, "atlas.face_size")) << out;
  EXPECT_TRUE(contains(out, "expected an integer")) << out;
}

TEST(EnvmapdConfig, MissingExplicitConfigIsAnError) {
  TempDir dir;
  KioskProcess d({testing::envmapd_binary(), "--config", dir.file("absent.toml"), "--backend", "none"});
  EXPECT_EQ(d.run(), std::optional<int>(1));
  EXPECT_TRUE(contains(d.output(), "absent.toml")) << d.output();
}

// The --max-* flags lower the protocol's limits: above a ceiling is an error like below a floor, not
// a silent clamp, and the message names the field.
TEST(EnvmapdConfig, ALimitFlagOutsideItsRangeIsAnError) {
  TempDir dir;
  for (const char* value : {"1073741824", "100"}) {  // 1 GiB over the 512 MiB ceiling; under the 4096 floor
    KioskProcess d(
        {testing::envmapd_binary(), "--socket", dir.file("s.sock"), "--backend", "none", "--max-frame-bytes", value});
    EXPECT_EQ(d.run(), std::optional<int>(2)) << value << ": " << d.output();
    EXPECT_TRUE(contains(d.output(), "max_frame_bytes")) << d.output();
  }
}

TEST(EnvmapdConfig, CheckConfigOnTheExample) {
  KioskProcess ok({testing::envmapd_binary(), "--check-config", source_dir() + "/systemd/envmapd.toml.example"});
  EXPECT_EQ(ok.run(), std::optional<int>(0)) << ok.output();
  EXPECT_TRUE(contains(ok.output(), "OK")) << ok.output();

  TempDir dir;
  const std::string bad = write_file(dir, "bad.toml", "[scene]\nmesh = \"teapot\"\n");
  KioskProcess fails({testing::envmapd_binary(), "--check-config", bad});
  EXPECT_EQ(fails.run(), std::optional<int>(1));
  EXPECT_TRUE(contains(fails.output(), "bad.toml:2:")) << fails.output();
  EXPECT_TRUE(contains(fails.output(), "scene.mesh")) << fails.output();

  // --set goes through the same checks.
  KioskProcess set({testing::envmapd_binary(), "--check-config", source_dir() + "/systemd/envmapd.toml.example",
                    "--set", "atlas.nope=1"});
  EXPECT_EQ(set.run(), std::optional<int>(1));
  EXPECT_TRUE(contains(set.output(), "atlas.nope")) << set.output();
}

TEST(EnvmapdConfig, MissingGpioChipIsAStartupError) {
  if (::access("/dev/gpiochip0", F_OK) == 0) GTEST_SKIP() << "this machine has /dev/gpiochip0";
  TempDir dir;
  const std::string path = write_file(
      dir, "gpio.toml", "[gpio]\nchip = \"/dev/gpiochip0\"\n[[gpio.inputs]]\nline = 17\naction = \"next-pose\"\n");
  KioskProcess d({testing::envmapd_binary(), "--config", path, "--backend", "none", "--socket", dir.file("s.sock")});
  EXPECT_EQ(d.run(), std::optional<int>(1));
  const std::string out = d.output();
  EXPECT_TRUE(contains(out, "/dev/gpiochip0")) << out;
  EXPECT_TRUE(contains(out, "gpio")) << out;
  EXPECT_FALSE(TestClient::connect(dir.file("s.sock"))) << "the daemon never listened";
}

TEST(EnvmapdConfig, ListCamerasWithoutCamerasExitsOne) {
  KioskProcess d({testing::envmapd_binary(), "--list-cameras"});
  const std::optional<int> status = d.run(30000ms);
  ASSERT_TRUE(status) << "--list-cameras must not hang";
  if (*status == 0) GTEST_SKIP() << "this machine has a camera: " << d.output();
  EXPECT_EQ(*status, 1);
  EXPECT_TRUE(contains(d.output(), "camera")) << d.output();
}

TEST(EnvmapdNotify, StatusReadyWatchdogReloadStop) {
  NotifyHarness notify;
  TempDir dir;
  KioskProcess d(
      {testing::envmapd_binary(), "--backend", "egl-surfaceless", "--face-size", "32", "--socket", dir.file("s.sock")},
      {{"NOTIFY_SOCKET", notify.path()}, {"WATCHDOG_USEC", "200000"}});
  d.start();
  ASSERT_TRUE(notify.wait_for("STATUS=")) << d.output();
  if (!notify.wait_for("READY=1")) {
    d.wait(5000ms);
    GTEST_SKIP() << "the daemon did not come up (no GL?): " << d.output();
  }
  // READY=1 comes only after the GL context: its STATUS= came first, and the log has the renderer.
  bool gl_status_before_ready = false;
  for (const std::string& m : notify.messages) {
    if (contains(m, "READY=1")) break;
    if (contains(m, "STATUS=creating the GL context")) gl_status_before_ready = true;
  }
  EXPECT_TRUE(gl_status_before_ready);
  EXPECT_TRUE(contains(d.output(), "renderer:")) << d.output();
  EXPECT_TRUE(TestClient::connect(dir.file("s.sock"))) << "READY=1 means clients can connect";

  // WATCHDOG_USEC=200 ms: a ping every 100 ms from the event loop.
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 2000ms)) << "ping " << i;

  d.signal(SIGHUP);
  EXPECT_TRUE(notify.wait_for("RELOADING=1", 10000ms));
  EXPECT_TRUE(notify.wait_for("READY=1", 10000ms)) << "READY=1 again after the reload";

  d.signal(SIGTERM);
  EXPECT_TRUE(notify.wait_for("STOPPING=1", 10000ms));
  EXPECT_EQ(d.wait(20000ms), std::optional<int>(0)) << d.output();
}

// The threads of process `pid` named `name` (/proc/PID/task/TID/comm; a thread inherits the name of
// the thread that created it).
std::vector<pid_t> threads_named(pid_t pid, const std::string& name) {
  const std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  std::vector<pid_t> found;
  DIR* dir = ::opendir(tasks.c_str());
  if (dir == nullptr) return found;
  while (dirent* e = ::readdir(dir)) {
    if (e->d_name[0] == '.') continue;
    std::string comm;
    std::getline(std::ifstream(tasks + "/" + e->d_name + "/comm"), comm);
    if (comm == name) found.push_back(static_cast<pid_t>(std::stoi(e->d_name)));
  }
  ::closedir(dir);
  return found;
}

// A hung worker, not a hung loop: the ray trace's threads are stopped in the middle of a job (ptrace
// stops single threads; SIGSTOP would stop the process) while the event loop goes on answering
// pings. The watchdog pings must stop after --hang-timeout-ms, so that systemd restarts the daemon,
// and come back once the worker moves again.
TEST(EnvmapdNotify, WatchdogStopsWhileAWorkerIsHung) {
  NotifyHarness notify;
  TempDir dir;
  const std::string sock = dir.file("s.sock");
  KioskProcess d({testing::envmapd_binary(), "--backend", "egl-surfaceless", "--face-size", "32", "--socket", sock,
                  "--hang-timeout-ms", "1000"},
                 {{"NOTIFY_SOCKET", notify.path()}, {"WATCHDOG_USEC", "200000"}});
  d.start();
  if (!notify.wait_for("READY=1")) {
    d.wait(5000ms);
    GTEST_SKIP() << "the daemon did not come up (no GL?): " << d.output();
  }
  ASSERT_TRUE(notify.wait_for("WATCHDOG=1", 2000ms));
  std::optional<TestClient> c = TestClient::connect(sock);
  ASSERT_TRUE(c && c->hello()) << d.output();
  // A 4096² ray trace takes seconds: its threads are inside it when they are stopped.
  ASSERT_TRUE(c->send(p::Render{.width = 4096, .height = 4096, .mode = p::RenderMode::Raytrace}, 2));
  std::this_thread::sleep_for(300ms);
  const std::vector<pid_t> trace = threads_named(d.pid(), "envmapd-trace");
  ASSERT_FALSE(trace.empty()) << "no envmapd-trace thread";
  for (pid_t t : trace) {
    if (::ptrace(PTRACE_SEIZE, t, nullptr, nullptr) != 0)
      GTEST_SKIP() << "ptrace is not allowed here: " << std::strerror(errno);
    ASSERT_EQ(::ptrace(PTRACE_INTERRUPT, t, nullptr, nullptr), 0) << std::strerror(errno);
    int status = 0;
    ASSERT_EQ(::waitpid(t, &status, __WALL), t);
  }

  // Pings go on for about hang_timeout, then stop: a gap of 600 ms (three intervals) within 10 s...
  bool withheld = false;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!withheld && std::chrono::steady_clock::now() < deadline) withheld = !notify.wait_for("WATCHDOG=1", 600ms);
  EXPECT_TRUE(withheld) << "the watchdog was still fed with the trace threads stopped";
  // ...and stay stopped, while the event loop itself answers.
  EXPECT_FALSE(notify.wait_for("WATCHDOG=1", 1000ms));
  ASSERT_TRUE(c->send(p::Ping{.payload = 5}, 3));
  std::optional<p::Pong> pong = c->expect<p::Pong>(3);
  EXPECT_TRUE(pong) << "the loop answers while a worker hangs";
  EXPECT_TRUE(contains(d.output(), "no longer feeding the watchdog")) << d.output();

  for (pid_t t : trace) EXPECT_EQ(::ptrace(PTRACE_DETACH, t, nullptr, nullptr), 0) << std::strerror(errno);
  EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 5000ms)) << "pings come back when the worker progresses again";
  EXPECT_EQ(d.stop(SIGTERM), std::optional<int>(0)) << d.output();
}

TEST(EnvmapdSocketActivation, UsesThePassedSocket) {
  const char* activate = "/usr/bin/systemd-socket-activate";
  if (::access(activate, X_OK) != 0) GTEST_SKIP() << "no systemd-socket-activate";
  TempDir dir;
  const std::string sock = dir.file("activated.sock");
  const std::string own = dir.file("own.sock");
  KioskProcess d({activate, "-l", sock, testing::envmapd_binary(), "--backend", "none", "--socket", own});
  d.start();
  std::optional<TestClient> c;
  for (int i = 0; i < 3000 && !c && d.running(); ++i) {
    c = TestClient::connect(sock);  // systemd-socket-activate starts envmapd on this first connection
    if (!c) std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(c) << d.output();
  ASSERT_TRUE(c->hello()) << d.output();
  ASSERT_TRUE(c->send(p::Ping{.payload = 42}, 2));
  std::optional<p::Pong> pong = c->expect<p::Pong>(2);
  ASSERT_TRUE(pong) << d.output();
  EXPECT_EQ(pong->payload, 42u);
  EXPECT_NE(::access(own.c_str(), F_OK), 0) << "with a passed socket the daemon binds none of its own";
  EXPECT_TRUE(contains(d.output(), "passed socket")) << d.output();
  EXPECT_FALSE(contains(d.output(), "(unknown)")) << "no LISTEN_FDNAMES: no name, not \"unknown\"";
  EXPECT_EQ(d.stop(SIGTERM), std::optional<int>(0)) << d.output();
}

// ---- In-process, on the fakes -----------------------------------------------------------------

constexpr uint32_t kW = 48, kH = 36;

// Runs the server's loop until `client` has a whole reply (or 30 s passed).
std::optional<testing::Received> await_reply(Server& server, TestClient& client) {
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < deadline) {
    if (server.step(5)) return std::nullopt;  // the daemon stopped
    // At least 2 ms: receive() rounds what is left down to whole milliseconds before it reads.
    if (std::optional<testing::Received> r = client.receive(5ms)) return r;
  }
  return std::nullopt;
}

template <class T>
std::optional<T> request(Server& server, TestClient& client, const auto& message, uint64_t id) {
  if (!client.send(message, id)) return std::nullopt;
  std::optional<testing::Received> r = await_reply(server, client);
  if (!r || !r->reply || r->header.request_id != id) return std::nullopt;
  if (T* v = std::get_if<T>(&*r->reply)) return std::move(*v);
  if (auto* e = std::get_if<p::ErrorReply>(&*r->reply)) ADD_FAILURE() << "error reply: " << e->message;
  return std::nullopt;
}

void pump(Server& server, std::chrono::milliseconds for_how_long) {
  const auto until = std::chrono::steady_clock::now() + for_how_long;
  while (std::chrono::steady_clock::now() < until) server.step(5);
}

class KioskServer : public ::testing::Test {
 protected:
  ServerConfig base_config() {
    ServerConfig c;
    c.socket_path = dir_.file("kiosk.sock");
    c.render.backend = "egl-surfaceless";
    c.scene.face_size = 32;
    c.handle_signals = false;
    return c;
  }
  // base_config() with a 30 Hz single-face camera feeding `faces`, and the fake camera's frames one
  // opaque primary colour (channel 0 red, 1 green, 2 blue).
  ServerConfig camera_feeding(std::vector<CubeFace> faces, size_t channel) {
    ServerConfig c = base_config();
    kiosk::CameraConfig cam;
    cam.mode = kiosk::CameraMode::SingleFace;
    cam.faces = std::move(faces);
    cam.refresh_hz = 30.0;
    c.kiosk.camera = cam;
    for (size_t i = 0; i < camera_frame_.rgba.size(); i += 4)
      camera_frame_.rgba[i + channel] = 255, camera_frame_.rgba[i + 3] = 255;
    return c;
  }
  ServerConfig red_camera_on_plus_y() { return camera_feeding({CubeFace::PosY}, 0); }
  // Starts the server with fakes that count their creation; skips without GL.
  void start(const ServerConfig& config) {
    KioskDevices devices;
    devices.gpio = [this]() -> std::unique_ptr<kiosk::GpioBackend> {
      ++gpio_created_;
      auto fake = std::make_unique<kiosk::FakeGpioBackend>("fakechip", 8);
      gpio_ = fake.get();
      return fake;
    };
    devices.camera = [this](const kiosk::CameraConfig&) -> std::unique_ptr<kiosk::CameraSource> {
      ++camera_created_;
      auto fake = std::make_unique<kiosk::FakeCameraSource>(camera_frame_);
      camera_ = fake.get();
      return fake;
    };
    devices.notifier = [this]() -> std::unique_ptr<kiosk::Notifier> {
      auto fake = std::make_unique<kiosk::FakeNotifier>();
      notifier_ = fake.get();
      return fake;
    };
    Result<std::unique_ptr<Server>> s = Server::create(config, std::move(devices));
    if (!s && contains(s.error().message, "GL")) GTEST_SKIP() << s.error().message;
    ASSERT_TRUE(s) << s.error().message;
    server_ = std::move(s.value());
    std::optional<TestClient> c = TestClient::connect(server_->socket_path());
    ASSERT_TRUE(c);
    client_.emplace(std::move(*c));
    ASSERT_TRUE(client_->send(p::Hello{.client_name = "kiosk-test"}, 1));
    std::optional<testing::Received> hello = await_reply(*server_, *client_);
    ASSERT_TRUE(hello && hello->reply && std::holds_alternative<p::HelloReply>(*hello->reply));
  }
  // Runs the server until the camera changes the environment (or 10 s pass); whether it did.
  bool wait_for_camera() {
    const uint64_t generation = server_->environment_generation();
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (server_->environment_generation() == generation && std::chrono::steady_clock::now() < deadline)
      server_->step(5);
    return server_->environment_generation() != generation;
  }

  std::vector<uint8_t> render(const p::Render& r) {
    std::optional<p::RenderedFrame> f = request<p::RenderedFrame>(*server_, *client_, r, ++id_);
    EXPECT_TRUE(f);
    return f ? f->inline_data : std::vector<uint8_t>{};
  }

  TempDir dir_;
  Image camera_frame_ = Image(8, 8);
  std::unique_ptr<Server> server_;
  std::optional<TestClient> client_;
  kiosk::FakeGpioBackend* gpio_ = nullptr;
  kiosk::FakeCameraSource* camera_ = nullptr;
  kiosk::FakeNotifier* notifier_ = nullptr;
  int gpio_created_ = 0, camera_created_ = 0;
  uint64_t id_ = 100;
};

p::Render default_view() {
  return p::Render{.width = kW, .height = kH};
}  // the protocol's default pose = [scene.pose]'s

TEST_F(KioskServer, GpioNextPoseUsesThePresetForTheNextRender) {
  ServerConfig c = base_config();
  kiosk::Pose left{.name = "left", .eye = {-3.0f, 0.5f, 0.0f}};
  c.kiosk.presets = {left};
  kiosk::GpioConfig g;
  g.chip = "fakechip";
  g.inputs = {{.line = 3, .active_low = false, .debounce_ms = 0, .action = kiosk::GpioAction::NextPose}};
  g.outputs = {{.line = 5, .mode = kiosk::GpioOutputMode::Rendering}};
  c.kiosk.gpio = g;
  start(c);
  if (!server_) return;
  EXPECT_EQ(gpio_created_, 1);
  EXPECT_EQ(camera_created_, 0) << "no [camera]: no camera source";
  ASSERT_NE(notifier_, nullptr);
  EXPECT_NE(std::find(notifier_->messages.begin(), notifier_->messages.end(), "READY=1"), notifier_->messages.end());

  const std::vector<uint8_t> before = render(default_view());
  p::Render preset = default_view();
  preset.eye = {left.eye.x, left.eye.y, left.eye.z};
  const std::vector<uint8_t> from_preset = render(preset);
  ASSERT_FALSE(before.empty());
  ASSERT_NE(before, from_preset);
  EXPECT_EQ(server_->kiosk_pose().name, "default");

  gpio_->inject({.line = 3, .active = true, .timestamp = 1s});
  pump(*server_, 50ms);
  EXPECT_EQ(server_->kiosk_pose().name, "left");
  EXPECT_EQ(render(default_view()), from_preset) << "the kiosk view follows the button";
  p::Render other = default_view();
  other.eye = {0.5f, 1.0f, 3.0f};
  EXPECT_NE(render(other), from_preset) << "an explicit pose is not replaced";
  p::Render exact = default_view();  // version 3 and later (the test client offers 1..4): it can say so
  exact.quality = p::RenderQuality{.flags = p::kQualityExactPose};
  EXPECT_EQ(render(exact), before) << "exact_pose: the default pose itself, not the preset";

  gpio_->inject({.line = 3, .active = false, .timestamp = 1100ms});
  gpio_->inject({.line = 3, .active = true, .timestamp = 2s});
  pump(*server_, 50ms);
  EXPECT_EQ(server_->kiosk_pose().name, "default") << "next-pose cycles back to scene.pose";
  EXPECT_EQ(render(default_view()), before);

  // The "rendering" output was driven on around the renders and is off between them.
  const std::vector<bool>& history = gpio_->output_history(5);
  EXPECT_NE(std::find(history.begin(), history.end(), true), history.end());
  EXPECT_FALSE(gpio_->output(5));
}

TEST_F(KioskServer, CameraRefreshesPlusYOnlyWhileAViewUsesIt) {
  start(red_camera_on_plus_y());
  if (!server_) return;
  EXPECT_EQ(camera_created_, 1);
  EXPECT_EQ(gpio_created_, 0) << "no [gpio]: no GPIO backend";
  ASSERT_TRUE(camera_->started());

  // A small mirror facing the eye reflects only towards +Z: no view samples +Y.
  p::UploadMesh quad;
  quad.positions = {{-0.2f, -0.2f, 0}, {0.2f, -0.2f, 0}, {0.2f, 0.2f, 0}, {-0.2f, 0.2f, 0}};
  quad.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  quad.indices = {0, 1, 2, 0, 2, 3};
  std::optional<p::MeshUploaded> mesh = request<p::MeshUploaded>(*server_, *client_, quad, ++id_);
  ASSERT_TRUE(mesh);
  ASSERT_TRUE(request<p::Ack>(*server_, *client_, p::SelectScene{.object = mesh->mesh}, ++id_));
  render(default_view());
  const uint64_t generation = server_->environment_generation();
  pump(*server_, 300ms);
  EXPECT_EQ(camera_->captures(), 0u) << "+Y is not used: nothing is captured";
  EXPECT_EQ(server_->environment_generation(), generation);

  // The sphere reflects the whole room, +Y included.
  ASSERT_TRUE(request<p::Ack>(*server_, *client_, p::SelectScene{}, ++id_));
  const std::vector<uint8_t> before = render(default_view());
  const bool refreshed = wait_for_camera();
  EXPECT_GT(camera_->captures(), 0u);
  ASSERT_TRUE(refreshed) << "the +Y face was refreshed";
  EXPECT_NE(render(default_view()), before) << "the sphere now reflects the camera's red +Y";
}

// The camera feeds one face; the render after its frame re-uploads that face alone (its atlas
// rectangle and the gutters it feeds), not the environment.
TEST_F(KioskServer, CameraFrameFeedingOneFaceUploadsOneFace) {
  start(camera_feeding({CubeFace::PosY}, 1));  // green
  if (!server_) return;

  const std::vector<uint8_t> before = render(default_view());  // the sphere: every face is in use
  const uint64_t full = server_->environment_full_uploads();
  const uint64_t faces = server_->environment_face_uploads();
  EXPECT_GE(full, 1u);
  EXPECT_EQ(faces, 6 * full) << "so far only whole uploads";

  ASSERT_TRUE(wait_for_camera()) << "the camera refreshed +Y";
  EXPECT_EQ(server_->environment_face_uploads(), faces) << "nothing is uploaded before a render needs it";

  const std::vector<uint8_t> after = render(default_view());
  EXPECT_NE(after, before) << "the sphere now reflects the camera's green +Y";
  EXPECT_EQ(server_->environment_full_uploads(), full) << "no whole upload for a camera frame";
  EXPECT_EQ(server_->environment_face_uploads(), faces + 1) << "one face fed, one face uploaded";
}

// A camera refresh is an environment change like an upload: a subscriber hears it, naming the face the
// camera fed and the generation it made (SPEC.md §5.19).
TEST_F(KioskServer, CameraRefreshIsAnEnvironmentChangedEventNamingItsFace) {
  start(red_camera_on_plus_y());
  if (!server_) return;
  ASSERT_TRUE(request<p::Ack>(*server_, *client_,
                              p::Subscribe{.events = p::event_bit(p::EventKind::EnvironmentChanged)}, ++id_));
  render(default_view());  // the sphere samples +Y, so the camera feeds it
  ASSERT_TRUE(wait_for_camera());
  std::optional<testing::Received> r = await_reply(*server_, *client_);
  ASSERT_TRUE(r && r->reply);
  const p::Event* event = std::get_if<p::Event>(&*r->reply);
  ASSERT_NE(event, nullptr);
  EXPECT_EQ(r->header.request_id, 0u);
  EXPECT_EQ(event->kind, p::EventKind::EnvironmentChanged);
  EXPECT_EQ(event->faces, 1u << static_cast<uint32_t>(CubeFace::PosY));
  EXPECT_GT(event->generation, 0u);
  EXPECT_LE(event->generation, server_->environment_generation());
}

// Frustum culling narrows what a close-up samples, and with it what the camera captures and the
// daemon uploads: a camera feeding all six faces refreshes only the faces the close-up uses.
TEST_F(KioskServer, CloseUpViewRefreshesOnlyTheFacesItSamples) {
  start(camera_feeding({CubeFace::PosX, CubeFace::NegX, CubeFace::PosY, CubeFace::NegY, CubeFace::PosZ, CubeFace::NegZ},
                       2));  // blue
  if (!server_) return;

  // Close to the sphere, looking at its upper edge through a narrow view: the culled buffer samples
  // four faces (back faces are kept: a render does not cull them, the mesh need not be closed).
  p::Render close_up = default_view();
  close_up.eye = {0.3f, 0.4f, 1.6f};
  close_up.target = {0.2f, 0.9f, 0.5f};
  close_up.vertical_fov_deg = 10.0f;
  const std::vector<uint8_t> before = render(close_up);  // from now on the close-up's faces are the ones in use
  // A capture requested before that render may still bring every face; the one after it may not.
  ASSERT_TRUE(wait_for_camera());
  render(close_up);
  const uint64_t full = server_->environment_full_uploads();
  const uint64_t faces = server_->environment_face_uploads();
  ASSERT_TRUE(wait_for_camera());

  const std::vector<uint8_t> after = render(close_up);
  EXPECT_NE(after, before) << "the close-up now reflects the camera";
  EXPECT_EQ(server_->environment_full_uploads(), full) << "no whole upload for a camera frame";
  const uint64_t uploaded = server_->environment_face_uploads() - faces;
  EXPECT_GE(uploaded, 1u);
  EXPECT_LT(uploaded, 6u) << "the culled close-up samples only some faces, and only those were captured";
}

TEST_F(KioskServer, NotifierStoppingOnShutdown) {
  start(base_config());
  if (!server_) return;
  EXPECT_EQ(gpio_created_ + camera_created_, 0);
  server_->request_reload();
  server_->request_stop();
  std::optional<int> status;
  for (int i = 0; i < 2000 && !status; ++i) status = server_->step(5);
  EXPECT_EQ(status, std::optional<int>(0));
  const std::vector<std::string>& m = notifier_->messages;
  auto at = [&](const std::string& s) { return std::find(m.begin(), m.end(), s) - m.begin(); };
  EXPECT_LT(at("STATUS=starting"), at("READY=1"));
  EXPECT_LT(at("READY=1"), at("RELOADING=1"));
  EXPECT_LT(at("RELOADING=1"), at("STOPPING=1"));
  EXPECT_NE(at("STOPPING=1"), static_cast<std::ptrdiff_t>(m.size()));
}

}  // namespace
}  // namespace envmap::server
