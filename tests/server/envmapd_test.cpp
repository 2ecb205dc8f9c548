// End-to-end: the envmapd binary on a temporary socket with software GL (EGL surfaceless, llvmpipe),
// driven by the protocol library. Skips when the machine has no GL.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

#include "daemon_process.h"
#include "geometry/scene.h"
#include "geometry/uv_generator.h"
#include "gl/renderer.h"
#include "io/cube_layout.h"
#include "io/hdr_image.h"
#include "io/image_file.h"
#include "server/memfd.h"

namespace envmap::server {
namespace {

using testing::DaemonProcess;
using testing::Received;
using testing::TestClient;
namespace p = protocol;

constexpr int kFaceSize = 64;
constexpr size_t kSphereTriangles = 800;
// The fast preset: one sample per pixel, no refinement, box projection only where a request asks,
// which is the frame gl::FrameOptions{} draws (EnvmapdDefaultQuality checks the default preset).
const std::vector<std::string> kArgs = {"--backend",          "egl-surfaceless",
                                        "--face-size",        std::to_string(kFaceSize),
                                        "--sphere-triangles", std::to_string(kSphereTriangles),
                                        "--stall-timeout-ms", "1500",
                                        "--quality",          "fast"};

// The pose and mode of a request as this test reads them, field by field, not through the server's
// own conversion (server/wire_convert.h): an expected frame made through the code under test would
// agree with a daemon that misreads a field.
Pose expected_pose(const p::Render& m) {
  Pose pose;
  pose.eye = glm::vec3(m.eye.x, m.eye.y, m.eye.z);
  pose.target = glm::vec3(m.target.x, m.target.y, m.target.z);
  pose.up = glm::vec3(m.up.x, m.up.y, m.up.z);
  pose.vfov_deg = m.vertical_fov_deg;
  pose.width = static_cast<int>(m.width);
  pose.height = static_cast<int>(m.height);
  return pose;
}

gl::RenderMode expected_mode(p::RenderMode mode) {
  switch (mode) {
    case p::RenderMode::Atlas: return gl::RenderMode::Atlas;
    case p::RenderMode::AtlasProj: return gl::RenderMode::AtlasProj;
    case p::RenderMode::CubemapVertex: return gl::RenderMode::CubemapVertex;
    case p::RenderMode::CubemapPixel: return gl::RenderMode::CubemapPixel;
    case p::RenderMode::Spheremap: return gl::RenderMode::Spheremap;
    case p::RenderMode::Raytrace: break;
  }
  ADD_FAILURE() << "no GL mode for wire mode " << static_cast<uint32_t>(mode);
  return gl::RenderMode::AtlasProj;
}

// The daemon's default scene rendered in this process: what every frame must equal.
class Reference {
 public:
  bool init(std::string& why) {
    gl::RendererOptions o;
    o.context.backend = "egl-surfaceless";
    auto r = gl::Renderer::create(o);
    if (!r) {
      why = r.error().message;
      return false;
    }
    renderer_ = std::move(r.value());
    const Scene scene = make_default_scene(kFaceSize);
    mirror_ = gl::mirror_geometry(scene.mirror, kSphereTriangles).value();
    return renderer_->set_environment({render_cube_faces(scene, kFaceSize), scene.room}) &&
           renderer_->set_mirror(mirror_.mesh, mirror_.transform);
  }
  Image render(const p::Render& m) {
    gl::FrameOptions f;
    f.mode = expected_mode(m.mode);
    f.box_projection = m.box_projection;
    return render(m, f);
  }
  Image render(const p::Render& m, const gl::FrameOptions& f) {
    Image out;
    EXPECT_TRUE(renderer_->render(expected_pose(m), f, out));
    return out;
  }
  const gl::MirrorGeometry& mirror() const { return mirror_; }

 private:
  std::unique_ptr<gl::Renderer> renderer_;
  gl::MirrorGeometry mirror_;
};

p::Render pose(float x, int w = 80, int h = 60) {
  return p::Render{.eye = {x, 1.2f, 3.2f},
                   .target = {0, 0, 0},
                   .width = static_cast<uint32_t>(w),
                   .height = static_cast<uint32_t>(h)};
}

std::vector<uint8_t> header_bytes(const char magic[4], uint16_t version, uint16_t type, uint32_t body, uint64_t id) {
  std::vector<uint8_t> b(magic, magic + 4);
  auto put = [&](uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  put(version, 2), put(type, 2), put(0, 4), put(body, 4), put(id, 8);
  return b;
}

class Envmapd : public ::testing::Test {
 protected:
  virtual std::vector<std::string> daemon_args() const { return kArgs; }
  void SetUp() override {
    std::string why;
    if (!reference_.init(why)) GTEST_SKIP() << "no GL (egl-surfaceless): " << why;
    if (!daemon_.start(daemon_args(), why)) GTEST_SKIP() << why;
  }
  void TearDown() override {
    if (daemon_.pid() > 0) {
      std::optional<int> status = daemon_.stop(SIGTERM);
      EXPECT_EQ(status, std::optional<int>(0)) << daemon_.log_text();
    }
  }
  TestClient client() {
    std::optional<TestClient> c = TestClient::connect(daemon_.socket());
    // A helper returning a value cannot ASSERT: fail the test and leave it by an exception (which
    // GoogleTest reports) rather than dereference an empty optional.
    if (!c) throw std::runtime_error("cannot connect to " + daemon_.socket());
    EXPECT_TRUE(c->hello());
    return std::move(*c);
  }
  std::optional<p::StatsReply> stats(TestClient& c) {
    c.send(p::GetStats{}, 999);
    return c.expect<p::StatsReply>(999);
  }
  // Asks for the stats on `c` until it is the daemon's only client, at most `tries` times `every` apart
  // (the daemon closes what other clients left on its loop, a little after they hang up); the last
  // stats into `last`, when given, for the caller to check.
  void wait_until_only_client(TestClient& c, int tries, std::chrono::milliseconds every,
                              std::optional<p::StatsReply>* last = nullptr) {
    for (int i = 0; i < tries; ++i) {
      std::optional<p::StatsReply> s = stats(c);
      ASSERT_TRUE(s);
      if (last) *last = s;
      if (s->clients_connected == 1) return;
      std::this_thread::sleep_for(every);
    }
  }
  // Renders `view` as request `id` on `c`: the frame, which must come, into `frame`.
  static void render(TestClient& c, const p::Render& view, uint64_t id, std::optional<p::RenderedFrame>& frame) {
    ASSERT_TRUE(c.send(view, id));
    frame = c.expect<p::RenderedFrame>(id);
    ASSERT_TRUE(frame);
  }
  // Uploads `environment` as request `id`, which must be acknowledged, then renders `view` as `id + 1`
  // into `frame`: how the environment tests get the frame of each environment they compare.
  static void upload_then_render(TestClient& c, const p::UploadEnvironment& environment, const p::Render& view,
                                 uint64_t id, std::optional<p::RenderedFrame>& frame) {
    ASSERT_TRUE(c.send(environment, id));
    ASSERT_TRUE(c.expect<p::Ack>(id));
    ASSERT_NO_FATAL_FAILURE(render(c, view, id + 1, frame));
  }
  // The next reply on `c`, which must be an error reply: into `error`, and the id of the request it
  // answers into `request_id` when given, for the tests of refused requests to check.
  static void next_error_reply(TestClient& c, p::ErrorReply& error, uint64_t* request_id = nullptr) {
    std::optional<Received> r = c.receive();
    ASSERT_TRUE(r && r->reply);
    const auto* e = std::get_if<p::ErrorReply>(&*r->reply);
    ASSERT_TRUE(e);
    error = *e;
    if (request_id) *request_id = r->header.request_id;
  }
  // Whether `c` still answers a ping (request `id`): the connection survived what came before.
  static bool pings(TestClient& c, uint64_t id) {
    return c.send(p::Ping{.payload = id}, id) && c.expect<p::Pong>(id).has_value();
  }
  // A client that sends its next pose before the last frame arrived: both frames come, older first
  // (the test of that, shared by the fixtures of both readbacks).
  void expect_two_renders_in_flight_answered_in_order() {
    TestClient c = client();
    int both_drawn = 0;
    for (int round = 0; round < 12 && both_drawn < 3; ++round) {
      const uint64_t first = 20 + 2 * static_cast<uint64_t>(round);
      const float x = 0.3f + 0.1f * static_cast<float>(round);
      // The render starts at the end of the loop turn that read it, and the ping is answered in that
      // turn or a later one; a little slack after the pong lets the turn end. A render still pending
      // when the next one arrives is superseded (SPEC.md §5.6), and the round is tried again.
      ASSERT_TRUE(c.send(pose(x), first));
      ASSERT_TRUE(c.send(p::Ping{.payload = first}, 200 + first));
      std::vector<Received> renders;  // the render replies, in the order they came
      for (bool ponged = false; !ponged;) {
        std::optional<Received> r = c.receive();
        ASSERT_TRUE(r && r->reply);
        ponged = r->header.request_id == 200 + first;
        if (!ponged) renders.push_back(std::move(*r));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      ASSERT_TRUE(c.send(pose(x + 0.05f), first + 1));
      while (renders.size() < 2) {
        std::optional<Received> r = c.receive();
        ASSERT_TRUE(r && r->reply);
        renders.push_back(std::move(*r));
      }
      EXPECT_EQ(renders[0].header.request_id, first) << "the older render is answered first";
      EXPECT_EQ(renders[1].header.request_id, first + 1);
      auto* older = std::get_if<p::RenderedFrame>(&*renders[0].reply);
      auto* newer = std::get_if<p::RenderedFrame>(&*renders[1].reply);
      ASSERT_NE(newer, nullptr);
      EXPECT_EQ(newer->inline_data, reference_.render(pose(x + 0.05f)).rgba);
      if (!older) {
        auto* e = std::get_if<p::ErrorReply>(&*renders[0].reply);
        ASSERT_NE(e, nullptr);
        EXPECT_EQ(e->code, p::ErrorCode::Superseded);
        continue;
      }
      EXPECT_EQ(older->inline_data, reference_.render(pose(x)).rgba);
      ++both_drawn;
    }
    EXPECT_EQ(both_drawn, 3);
  }
  Reference reference_;
  DaemonProcess daemon_;
};

TEST_F(Envmapd, HelloRenderRawAndPngUvsAndStats) {
  std::optional<TestClient> c = TestClient::connect(daemon_.socket());
  ASSERT_TRUE(c);
  ASSERT_TRUE(c->send(p::Hello{.client_name = "it"}, 1));
  std::optional<p::HelloReply> hello = c->expect<p::HelloReply>(1);
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->version, 4u);
  EXPECT_EQ(hello->capabilities.active_backend, p::Backend::EglSurfaceless);
  EXPECT_EQ(hello->capabilities.deliveries.size(), 2u) << "a Unix socket offers memfd";

  const p::Render raw = pose(0.6f);
  ASSERT_TRUE(c->send(raw, 2));
  std::optional<p::RenderedFrame> frame = c->expect<p::RenderedFrame>(2);
  ASSERT_TRUE(frame);
  const Image expected = reference_.render(raw);
  EXPECT_EQ(frame->width, 80u);
  EXPECT_EQ(frame->inline_data, expected.rgba) << "the daemon's frame equals an in-process render";

  p::Render png = raw;
  png.format = p::ImageFormat::Png;
  ASSERT_TRUE(c->send(png, 3));
  std::optional<p::RenderedFrame> pf = c->expect<p::RenderedFrame>(3);
  ASSERT_TRUE(pf);
  Result<Image> decoded = decode_png(pf->inline_data.data(), pf->inline_data.size());
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_EQ(decoded->rgba, expected.rgba);

  const p::GetUvs uvs{.eye = {0.6f, 1.2f, 3.2f}, .cull_backfaces = false, .face_size = 64, .gutter = 2};
  ASSERT_TRUE(c->send(uvs, 4));
  std::optional<p::UvBufferReply> ub = c->expect<p::UvBufferReply>(4);
  ASSERT_TRUE(ub);
  UvGenerator gen;
  UvBuffer direct;
  UvOptions o;
  o.layout.face_size = 64;
  ASSERT_TRUE(gen.generate(reference_.mirror().mesh, ObjectTransform{}, {0.6f, 1.2f, 3.2f}, o, direct));
  EXPECT_EQ(ub->indices, direct.indices);
  ASSERT_EQ(ub->vertices.size(), direct.vertices.size());
  EXPECT_EQ(std::memcmp(ub->vertices.data(), direct.vertices.data(), direct.vertices.size() * sizeof(UvVertex)), 0);
  EXPECT_GT(ub->counters.generate_ns, 0u);

  // The same eye, a different view direction: the UV buffer comes from the cache.
  ASSERT_TRUE(c->send(uvs, 5));
  std::optional<p::UvBufferReply> again = c->expect<p::UvBufferReply>(5);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->counters.generate_ns, 0u);
  std::optional<p::StatsReply> s = stats(*c);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->frames_rendered, 2u);
  // Generated: the raw render's and the first get_uvs'. Reused: the PNG render (same pose as the raw
  // one) and the second get_uvs.
  EXPECT_EQ(s->uv_buffers_generated, 2u);
  EXPECT_EQ(s->uv_cache_hits, 2u);
  EXPECT_EQ(s->clients_connected, 1u);
}

// An eye exactly on a mesh vertex leaves that vertex's reflection undefined: the request's fault,
// answered invalid_field naming the vertex (SPEC.md §5.6), not internal; the connection goes on.
TEST_F(Envmapd, AnEyeOnAMeshVertexIsTheRequestsFault) {
  TestClient c = client();
  const glm::vec3 pole = reference_.mirror().mesh.positions[0];
  ASSERT_TRUE(
      c.send(p::GetUvs{.eye = {pole.x, pole.y, pole.z}, .cull_backfaces = false, .face_size = 64, .gutter = 2}, 3));
  p::ErrorReply e;
  uint64_t id = 0;
  ASSERT_NO_FATAL_FAILURE(next_error_reply(c, e, &id));
  EXPECT_EQ(id, 3u);
  EXPECT_EQ(e.code, p::ErrorCode::InvalidField);
  EXPECT_NE(e.message.find("vertex 0"), std::string::npos) << e.message;
  EXPECT_TRUE(pings(c, 4));
}

TEST_F(Envmapd, DeliversLargeFramesAsASealedMemfd) {
  TestClient c = client();
  p::Render m = pose(-0.8f, 256, 192);
  m.delivery = p::Delivery::Memfd;
  ASSERT_TRUE(c.send(m, 2));
  Received raw;
  std::optional<p::RenderedFrame> frame = c.expect<p::RenderedFrame>(2, &raw);
  ASSERT_TRUE(frame);
  ASSERT_TRUE(raw.fd.valid()) << "the fd travels with the frame";
  EXPECT_TRUE(frame->inline_data.empty());
  const Image expected = reference_.render(m);
  ASSERT_EQ(frame->memfd_size, expected.rgba.size());
  EXPECT_EQ(memfd_seals(raw.fd.get()), static_cast<int>(kFrameSeals));
  struct stat st {};
  ASSERT_EQ(::fstat(raw.fd.get(), &st), 0);
  ASSERT_EQ(static_cast<uint64_t>(st.st_size), frame->memfd_size);
  void* map = ::mmap(nullptr, frame->memfd_size, PROT_READ, MAP_SHARED, raw.fd.get(), 0);
  ASSERT_NE(map, MAP_FAILED);
  EXPECT_EQ(std::memcmp(map, expected.rgba.data(), expected.rgba.size()), 0);
  ::munmap(map, frame->memfd_size);
}

// A 1080p frame's memfd is padded to whole huge pages where shared memory gets them (this machine's
// shmem_enabled decides, for the daemon and this test alike; with "never" the file is exact): the
// image is at its start, equal to the same pose delivered inline, and the padding reads as zeros
// (SPEC.md §6).
TEST_F(Envmapd, PadsALargeMemfdFrameToWholeHugePagesWhereTheyAreOnOffer) {
  TestClient c = client();
  p::Render m = pose(0.3f, 1920, 1080);
  ASSERT_TRUE(c.send(m, 3));
  std::optional<p::RenderedFrame> inline_frame = c.expect<p::RenderedFrame>(3);
  ASSERT_TRUE(inline_frame);
  const std::vector<uint8_t>& image = inline_frame->inline_data;
  m.delivery = p::Delivery::Memfd;
  ASSERT_TRUE(c.send(m, 4));
  Received raw;
  std::optional<p::RenderedFrame> frame = c.expect<p::RenderedFrame>(4, &raw);
  ASSERT_TRUE(frame);
  ASSERT_TRUE(raw.fd.valid());
  ASSERT_EQ(frame->memfd_size, image.size()) << "byte_length is the image, never the padding";
  struct stat st {};
  ASSERT_EQ(::fstat(raw.fd.get(), &st), 0);
  const size_t file = static_cast<size_t>(st.st_size);
  EXPECT_EQ(file, frame_memfd_size(image.size())) << "huge pages of " << shmem_huge_page_size() << " bytes";
  void* map = ::mmap(nullptr, file, PROT_READ, MAP_SHARED, raw.fd.get(), 0);
  ASSERT_NE(map, MAP_FAILED);
  const auto* bytes = static_cast<const uint8_t*>(map);
  EXPECT_EQ(std::memcmp(bytes, image.data(), image.size()), 0);
  EXPECT_TRUE(std::all_of(bytes + image.size(), bytes + file, [](uint8_t b) { return b == 0; }));
  ::munmap(map, file);
}

// The frame's timing fields carry the renderer's own split: UV generation, then the rest of the GL
// work, then the readback. A second render of the same pose reuses the UV buffer (uv_ns 0).
TEST_F(Envmapd, ReportsWhereAFrameSpentItsTime) {
  TestClient c = client();
  for (p::Delivery delivery : {p::Delivery::Inline, p::Delivery::Memfd}) {
    p::Render m = pose(delivery == p::Delivery::Inline ? -0.45f : 0.45f, 160, 120);
    m.mode = p::RenderMode::AtlasProj;
    m.delivery = delivery;
    ASSERT_TRUE(c.send(m, 10));
    std::optional<p::RenderedFrame> fresh = c.expect<p::RenderedFrame>(10);
    ASSERT_TRUE(fresh);
    EXPECT_GT(fresh->timing.uv_ns, 0u) << "a new eye generates its UV buffer";
    EXPECT_GT(fresh->timing.render_ns, 0u);
    EXPECT_GT(fresh->timing.readback_ns, 0u);
    EXPECT_EQ(fresh->timing.encode_ns, 0u) << "raw frames are not encoded";
    ASSERT_TRUE(c.send(m, 11));
    std::optional<p::RenderedFrame> again = c.expect<p::RenderedFrame>(11);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->timing.uv_ns, 0u) << "the same eye reuses the UV buffer";
    EXPECT_GT(again->timing.readback_ns, 0u);
  }
}

// Several rounds of four clients at once: the GL thread draws one client's frame while the UV thread
// makes the next one's buffer (the two-stage pipeline), and no frame is drawn with another's buffer.
TEST_F(Envmapd, ConcurrentClientsWithDifferentPosesGetTheirOwnFrames) {
  constexpr int kClients = 4;
  constexpr int kRounds = 3;
  std::vector<TestClient> clients;
  for (int i = 0; i < kClients; ++i) clients.push_back(client());
  auto eye_of = [](int client, int round) {
    return -1.5f + static_cast<float>(client) + 0.05f * static_cast<float>(round);
  };
  for (int round = 0; round < kRounds; ++round) {
    const uint64_t id = 10 + static_cast<uint64_t>(round);
    for (int i = 0; i < kClients; ++i) ASSERT_TRUE(clients[static_cast<size_t>(i)].send(pose(eye_of(i, round)), id));
    for (int i = 0; i < kClients; ++i) {
      std::optional<p::RenderedFrame> f = clients[static_cast<size_t>(i)].expect<p::RenderedFrame>(id);
      ASSERT_TRUE(f) << "client " << i << ", round " << round;
      EXPECT_EQ(f->inline_data, reference_.render(pose(eye_of(i, round))).rgba)
          << "client " << i << ", round " << round;
    }
  }
  std::optional<p::StatsReply> s = stats(clients[0]);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->frames_rendered, uint64_t{kClients * kRounds});
  EXPECT_EQ(s->uv_buffers_generated, uint64_t{kClients * kRounds}) << "every eye is new: one buffer each";
  EXPECT_EQ(s->uv_cache_hits, 0u);
}

// A client that sends its next pose before the last frame arrived: the second render's UV buffer is
// made while the first frame is drawn, and the two frames come back in the order they were asked.
TEST_F(Envmapd, TwoRendersInFlightOnOneConnectionAreAnsweredInOrder) {
  ASSERT_NO_FATAL_FAILURE(expect_two_renders_in_flight_answered_in_order());
}

// A daemon started with no quality settings draws the balanced preset (gl/quality_preset.h): 2x2
// samples per pixel, refinement to 0.25 texel and box projection, since the built-in room's
// environment is captured in the room. The frame is the in-process render with those options, written
// out here rather than taken from gl::quality_knobs, so that a preset that changes fails this test.
// A version 4 request that names the fast preset gets the one-sample frame.
class EnvmapdDefaultQuality : public Envmapd {
 protected:
  std::vector<std::string> daemon_args() const override {
    return {kArgs.begin(), kArgs.end() - 2};  // without --quality fast
  }
};

TEST_F(EnvmapdDefaultQuality, DrawsTheBalancedFrame) {
  TestClient c = client();
  for (p::RenderMode mode : {p::RenderMode::AtlasProj, p::RenderMode::CubemapPixel}) {
    p::Render m = pose(0.6f);
    m.mode = mode;
    ASSERT_TRUE(c.send(m, 2));
    std::optional<p::RenderedFrame> frame = c.expect<p::RenderedFrame>(2);
    ASSERT_TRUE(frame);
    gl::FrameOptions balanced;
    balanced.mode = expected_mode(mode);
    balanced.samples_per_axis = 2;
    balanced.box_projection = true;
    if (mode == p::RenderMode::AtlasProj) {
      balanced.uv.max_direction_error = 0.25f;
      // The daemon leaves out the back faces of a closed mirror seen from outside (the sphere here):
      // refinement then splits only the front faces' edges, which moves no pixel's sample but does
      // change the triangles' rasterisation order of equal-depth fragments.
      balanced.uv.cull_backfaces = true;
    }
    const Image expected = reference_.render(m, balanced);
    EXPECT_EQ(frame->inline_data, expected.rgba) << p::render_mode_name(mode) << ": the balanced frame";

    p::Render fast = m;
    fast.quality = p::RenderQuality{};
    fast.preset_quality = p::RenderPresetQuality{.preset = p::QualityPreset::Fast};
    ASSERT_TRUE(c.send(fast, 3));
    std::optional<p::RenderedFrame> fast_frame = c.expect<p::RenderedFrame>(3);
    ASSERT_TRUE(fast_frame);
    EXPECT_EQ(fast_frame->inline_data, reference_.render(m).rgba) << p::render_mode_name(mode) << ": fast";
  }
}

// The daemon with pixel-buffer readback (--readback pixel-buffer; auto takes direct on llvmpipe): a
// frame waits in readback while the next one draws, and every frame, inline or memfd, must equal the
// in-process render, answered to its own client in order.
class EnvmapdPixelBufferReadback : public Envmapd {
 protected:
  std::vector<std::string> daemon_args() const override {
    std::vector<std::string> args = kArgs;
    args.insert(args.end(), {"--readback", "pixel-buffer"});
    return args;
  }
};

TEST_F(EnvmapdPixelBufferReadback, ConcurrentClientsGetTheirOwnFramesInOrder) {
  constexpr int kClients = 4;
  constexpr int kRounds = 3;
  std::vector<TestClient> clients;
  for (int i = 0; i < kClients; ++i) clients.push_back(client());
  auto view = [](int client, int round) {
    p::Render m = pose(-1.5f + static_cast<float>(client) + 0.05f * static_cast<float>(round), 96 + 8 * client, 64);
    m.mode = client == 3 ? p::RenderMode::CubemapPixel : p::RenderMode::AtlasProj;
    m.delivery = client % 2 == 1 ? p::Delivery::Memfd : p::Delivery::Inline;
    return m;
  };
  for (int round = 0; round < kRounds; ++round) {
    const uint64_t id = 10 + static_cast<uint64_t>(round);
    for (int i = 0; i < kClients; ++i) ASSERT_TRUE(clients[static_cast<size_t>(i)].send(view(i, round), id));
    for (int i = 0; i < kClients; ++i) {
      TestClient& c = clients[static_cast<size_t>(i)];
      Received raw;
      std::optional<p::RenderedFrame> f = c.expect<p::RenderedFrame>(id, &raw);
      ASSERT_TRUE(f) << "client " << i << ", round " << round;
      const std::vector<uint8_t> expected = reference_.render(view(i, round)).rgba;
      if (view(i, round).delivery == p::Delivery::Memfd) {
        ASSERT_TRUE(raw.fd.valid());
        ASSERT_EQ(f->memfd_size, expected.size());
        void* map = ::mmap(nullptr, f->memfd_size, PROT_READ, MAP_SHARED, raw.fd.get(), 0);
        ASSERT_NE(map, MAP_FAILED);
        EXPECT_EQ(std::memcmp(map, expected.data(), expected.size()), 0) << "client " << i << ", round " << round;
        ::munmap(map, f->memfd_size);
        ASSERT_TRUE(c.send(p::ReleaseFrame{.sequence = f->sequence}, 500 + id));
        ASSERT_TRUE(c.expect<p::Ack>(500 + id));
      } else {
        EXPECT_EQ(f->inline_data, expected) << "client " << i << ", round " << round;
      }
    }
  }
  std::optional<p::StatsReply> s = stats(clients[0]);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->frames_rendered, uint64_t{kClients * kRounds});
}

// As Envmapd.TwoRendersInFlightOnOneConnectionAreAnsweredInOrder, with the older frame in readback
// while the newer one draws.
TEST_F(EnvmapdPixelBufferReadback, TwoRendersInFlightOnOneConnectionAreAnsweredInOrder) {
  ASSERT_NO_FATAL_FAILURE(expect_two_renders_in_flight_answered_in_order());
}

TEST_F(Envmapd, ANewerRenderSupersedesAPendingOne) {
  TestClient c = client();
  std::vector<uint8_t> burst;
  for (uint64_t id = 10; id < 15; ++id) c.append(pose(0.1f * static_cast<float>(id)), id, burst);
  ASSERT_TRUE(c.send_raw(burst));  // one write: the daemon reads all five before it renders
  int superseded = 0;
  std::optional<p::RenderedFrame> last;
  for (int i = 0; i < 5; ++i) {
    std::optional<Received> r = c.receive();
    ASSERT_TRUE(r && r->reply);
    if (auto* e = std::get_if<p::ErrorReply>(&*r->reply)) {
      EXPECT_EQ(e->code, p::ErrorCode::Superseded);
      ++superseded;
    } else if (auto* f = std::get_if<p::RenderedFrame>(&*r->reply)) {
      EXPECT_EQ(r->header.request_id, 14u) << "the newest pose is the one rendered";
      last = *f;
    }
  }
  EXPECT_EQ(superseded, 4);
  ASSERT_TRUE(last);
  EXPECT_EQ(last->inline_data, reference_.render(pose(1.4f)).rgba);
}

TEST_F(Envmapd, HostileInputIsContainedAndLeavesNoDescriptorsBehind) {
  TestClient good = client();
  ASSERT_TRUE(good.send(p::Ping{.payload = 1}, 100));
  ASSERT_TRUE(good.expect<p::Pong>(100));
  // The start-up probe's connection may still be closing: measure once only this client is left.
  ASSERT_NO_FATAL_FAILURE(wait_until_only_client(good, 200, std::chrono::milliseconds(10)));
  const int baseline = daemon_.fd_count();
  ASSERT_GT(baseline, 0);

  struct Case {
    std::string name;
    std::vector<uint8_t> bytes;
    std::optional<p::ErrorCode> code;  // the error reply expected, if any
    bool closes;
  };
  std::vector<Case> cases;
  cases.push_back({"wrong magic", header_bytes("EMAX", 1, 1, 0, 1), p::ErrorCode::BadMagic, true});
  cases.push_back({"wrong version", header_bytes("EMAP", 7, 1, 0, 1), p::ErrorCode::UnsupportedFrameVersion, true});
  cases.push_back({"over-limit length", header_bytes("EMAP", 1, 5, 0xFFFFFFF8u, 1), p::ErrorCode::FrameTooLarge, true});
  {
    std::vector<uint8_t> unknown = p::encode(p::Hello{}, 1);
    std::vector<uint8_t> u = header_bytes("EMAP", 1, 0x0077, 0, 2);
    unknown.insert(unknown.end(), u.begin(), u.end());
    cases.push_back({"unknown type", unknown, p::ErrorCode::UnknownMessageType, false});
  }
  {
    std::vector<uint8_t> before_hello = p::encode(p::Ping{}, 5);
    cases.push_back({"request before hello", before_hello, p::ErrorCode::HelloRequired, false});
  }
  {
    std::vector<uint8_t> truncated = p::encode(p::Hello{}, 1);
    std::vector<uint8_t> r = p::encode(pose(0.0f), 2);
    truncated.insert(truncated.end(), r.begin(), r.begin() + 30);  // then hang up mid-message
    cases.push_back({"disconnect mid-message", truncated, std::nullopt, false});
  }
  {
    std::mt19937 rng(7);
    std::vector<uint8_t> garbage(5000);
    for (uint8_t& b : garbage) b = static_cast<uint8_t>(rng());
    cases.push_back({"garbage", garbage, p::ErrorCode::BadMagic, true});
  }

  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    std::optional<TestClient> bad = TestClient::connect(daemon_.socket());
    ASSERT_TRUE(bad);
    ASSERT_TRUE(bad->send_raw(k.bytes));
    if (k.code) {
      std::optional<Received> r;
      // Skip the hello_reply of the cases that said hello first.
      do r = bad->receive();
      while (r && r->reply && std::holds_alternative<p::HelloReply>(*r->reply));
      ASSERT_TRUE(r && r->reply);
      auto* e = std::get_if<p::ErrorReply>(&*r->reply);
      ASSERT_TRUE(e);
      EXPECT_EQ(e->code, *k.code) << e->message;
      if (k.closes) {
        EXPECT_EQ(r->header.request_id, 0u);
        EXPECT_TRUE(bad->wait_closed()) << "a framing error closes the connection";
      } else {
        ASSERT_TRUE(bad->send(p::Ping{.payload = 3}, 77)) << "a message error leaves it usable";
        std::optional<Received> next = bad->receive();
        ASSERT_TRUE(next && next->reply);
      }
    }
    // The well-behaved client is unaffected.
    ASSERT_TRUE(good.send(p::Ping{.payload = 42}, 101));
    std::optional<p::Pong> pong = good.expect<p::Pong>(101);
    ASSERT_TRUE(pong);
    EXPECT_EQ(pong->payload, 42u);
  }
  // Every hostile client is gone: the daemon's descriptors return to the baseline.
  int now = -1;
  for (int i = 0; i < 200 && now != baseline; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    // A ping makes the daemon run a loop iteration, which closes what its peers left.
    good.send(p::Ping{}, 102);
    good.expect<p::Pong>(102);
    now = daemon_.fd_count();
  }
  EXPECT_EQ(now, baseline);
  std::optional<p::StatsReply> s = stats(good);
  ASSERT_TRUE(s);
  EXPECT_GE(s->framing_errors, 4u);
  EXPECT_EQ(s->clients_connected, 1u);
}

// The daemon's resident anonymous memory (its heap), from /proc/PID/status, in kB; -1 if unknown.
// RssAnon rather than VmRSS: memfd frames the pool keeps ready are shared memory, not a leak.
long resident_anon_kb(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("RssAnon:", 0) == 0) return std::strtol(line.c_str() + 8, nullptr, 10);
  return -1;
}

// Clients that announce a large frame, send megabytes of it and hang up leave no memory behind:
// after two rounds (which let the allocator settle on its high-water mark) six more do not grow the
// daemon's heap by more than 32 MiB, where a leak of the buffered bytes would add 24 MiB per round
// (144 MiB). The margin absorbs allocator fragmentation, which varies with how reads interleave.
TEST_F(Envmapd, HostileClientsLeaveNoMemoryBehind) {
  TestClient good = client();
  constexpr size_t kClients = 6;
  constexpr size_t kSent = 4u << 20;
  auto round = [&] {
    std::vector<TestClient> bad;
    std::vector<uint8_t> bytes = header_bytes("EMAP", 1, 5, 64u << 20, 9);  // a 64 MiB render body...
    bytes.resize(bytes.size() + kSent, 0xAB);                               // ...of which 4 MiB arrive
    for (size_t i = 0; i < kClients; ++i) {
      std::optional<TestClient> c = TestClient::connect(daemon_.socket());
      ASSERT_TRUE(c);
      ASSERT_TRUE(c->send_raw(bytes));
      bad.push_back(std::move(*c));
    }
    // Let the daemon read it all, then hang up mid-frame.
    ASSERT_TRUE(good.send(p::Ping{.payload = 5}, 300));
    ASSERT_TRUE(good.expect<p::Pong>(300));
    bad.clear();
    ASSERT_NO_FATAL_FAILURE(wait_until_only_client(good, 200, std::chrono::milliseconds(10)));
  };
  round();
  round();
  const long settled = resident_anon_kb(daemon_.pid());
  ASSERT_GT(settled, 0);
  for (int i = 0; i < 6; ++i) round();
  const long after = resident_anon_kb(daemon_.pid());
  std::printf("daemon heap: %ld kB after two rounds, %ld kB after six more\n", settled, after);
  EXPECT_LT(after, settled + 32 * 1024) << "the daemon's heap grew by " << (after - settled) << " kB";
}

p::EnvironmentImage raw_image(const Image& image) {
  return p::EnvironmentImage{.format = p::ImageFormat::RawRgba8,
                             .width = static_cast<uint32_t>(image.width),
                             .height = static_cast<uint32_t>(image.height),
                             .data = image.rgba};
}

// An environment uploaded as six faces and the same faces as one 3x2 PNG or one cross give the same
// frame, which differs from the built-in room's; a cross of the wrong shape is refused and the
// connection stays usable.
TEST_F(Envmapd, UploadedEnvironmentsInEveryLayoutReplaceTheRoom) {
  TestClient c = client();
  const p::Render view = pose(0.6f);
  std::optional<p::RenderedFrame> room;
  ASSERT_NO_FATAL_FAILURE(render(c, view, 1, room));

  // The room's walls with their colours swapped around: a different environment of the same size.
  std::array<Image, 6> faces = make_wall_textures(32);
  std::swap(faces[0], faces[5]);
  std::swap(faces[2], faces[3]);
  p::UploadEnvironment six{.layout = p::EnvironmentLayout::SixFaces};
  for (const Image& f : faces) six.images.push_back(raw_image(f));
  std::optional<p::RenderedFrame> from_six;
  ASSERT_NO_FATAL_FAILURE(upload_then_render(c, six, view, 2, from_six));
  EXPECT_NE(from_six->inline_data, room->inline_data);

  Result<Image> grid = io::layout_from_faces(faces, io::CubeLayout::Grid3x2);
  ASSERT_TRUE(grid);
  Result<std::vector<uint8_t>> png = encode_png(grid.value());
  ASSERT_TRUE(png);
  p::UploadEnvironment one{.layout = p::EnvironmentLayout::Grid3x2};
  one.images.push_back(
      p::EnvironmentImage{.format = p::ImageFormat::Png, .width = 96, .height = 64, .data = png.value()});
  std::optional<p::RenderedFrame> from_grid;
  ASSERT_NO_FATAL_FAILURE(upload_then_render(c, one, view, 4, from_grid));
  EXPECT_EQ(from_grid->inline_data, from_six->inline_data);

  Result<Image> cross = io::layout_from_faces(faces, io::CubeLayout::HorizontalCross);
  ASSERT_TRUE(cross);
  p::UploadEnvironment crossed{.layout = p::EnvironmentLayout::HorizontalCross};
  crossed.images.push_back(raw_image(cross.value()));
  std::optional<p::RenderedFrame> from_cross;
  ASSERT_NO_FATAL_FAILURE(upload_then_render(c, crossed, view, 6, from_cross));
  EXPECT_EQ(from_cross->inline_data, from_six->inline_data);

  // A 3x2 image whose cells are not square is an error reply; the connection keeps working.
  Image wrong(90, 64);
  p::UploadEnvironment bad{.layout = p::EnvironmentLayout::Grid3x2};
  bad.images.push_back(raw_image(wrong));
  ASSERT_TRUE(c.send(bad, 8));
  p::ErrorReply e;
  uint64_t id = 0;
  ASSERT_NO_FATAL_FAILURE(next_error_reply(c, e, &id));
  EXPECT_EQ(id, 8u);
  EXPECT_TRUE(pings(c, 9));
}

TEST_F(Envmapd, AStalledClientDoesNotHoldUpOthersAndIsDisconnected) {
  TestClient stalled = client();
  int small = 4096;  // the kernel buffers little for it, so its replies back up in the daemon
  ::setsockopt(stalled.fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  std::vector<uint8_t> burst;
  for (uint64_t id = 10; id < 40; ++id) stalled.append(pose(0.05f * static_cast<float>(id), 512, 512), id, burst);
  ASSERT_TRUE(stalled.send_raw(burst));  // ...and never reads a reply
  TestClient good = client();
  for (uint64_t id = 2; id < 6; ++id) {
    ASSERT_TRUE(good.send(pose(0.5f), id));
    std::optional<p::RenderedFrame> f = good.expect<p::RenderedFrame>(id);
    ASSERT_TRUE(f) << "the well-behaved client is served while the other one stalls";
    EXPECT_EQ(f->inline_data, reference_.render(pose(0.5f)).rgba);
  }
  // The stall timeout (1.5 s here) disconnects the client whose replies make no progress.
  std::optional<p::StatsReply> s;
  ASSERT_NO_FATAL_FAILURE(wait_until_only_client(good, 100, std::chrono::milliseconds(50), &s));
  EXPECT_EQ(s->clients_connected, 1u);
  EXPECT_LT(s->frames_rendered, 30u + 4u) << "the stalled client's backlog was not all rendered";
}

TEST_F(Envmapd, SighupReloadsTheConfiguredScene) {
  TestClient c = client();
  const p::Render m = pose(0.6f);
  ASSERT_TRUE(c.send(p::SelectScene{.object = p::TorusParams{}, .room_half_size = 5.0f}, 2));
  ASSERT_TRUE(c.expect<p::Ack>(2));
  std::optional<p::RenderedFrame> torus;
  ASSERT_NO_FATAL_FAILURE(render(c, m, 3, torus));
  const Image sphere = reference_.render(m);
  EXPECT_NE(torus->inline_data, sphere.rgba);
  daemon_.signal(SIGHUP);
  // The reload happens on the daemon's loop; a later ping is answered after it.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::optional<p::RenderedFrame> after;
  ASSERT_NO_FATAL_FAILURE(render(c, m, 4, after));
  EXPECT_EQ(after->inline_data, sphere.rgba);
}

TEST_F(Envmapd, SigtermAnswersThePendingRenderThenExitsZero) {
  TestClient c = client();
  ASSERT_TRUE(c.send(pose(0.3f, 320, 240), 2));
  daemon_.signal(SIGTERM);
  std::optional<Received> r = c.receive();
  ASSERT_TRUE(r && r->reply);
  // Either the render was read before the signal (a frame) or after it (ShuttingDown); never lost.
  if (auto* e = std::get_if<p::ErrorReply>(&*r->reply))
    EXPECT_EQ(e->code, p::ErrorCode::ShuttingDown);
  else
    EXPECT_TRUE(std::holds_alternative<p::RenderedFrame>(*r->reply));
  std::optional<int> status = daemon_.stop(0);  // signal 0: just wait
  EXPECT_EQ(status, std::optional<int>(0)) << daemon_.log_text();
}

}  // namespace
}  // namespace envmap::server

namespace envmap::server {
namespace {

// HDR environments over the socket (SPEC.md §5.5): on version 2 a Radiance strip is tone-mapped by
// the daemon exactly as io decodes it (so its frame is the frame of those RGBA8 texels uploaded raw),
// and its exposure changes the frame; a broken file is image_decode_failed naming the image; a
// version 1 connection refuses the format as any unknown format.
TEST_F(Envmapd, HdrEnvironmentsAreToneMappedOnVersionTwoAndUnknownOnVersionOne) {
  std::vector<float> rgb(96 * 16 * 3);
  for (size_t i = 0; i < rgb.size(); ++i)
    rgb[i] = static_cast<float>((i * 37) % 101) * 0.05f + (i % 3 == 0 ? 30.0f : 0.0f);
  const std::vector<uint8_t> hdr = io::encode_radiance(rgb.data(), 96, 16).value();
  const p::Render view = pose(0.6f);

  TestClient c = client();
  p::UploadEnvironment upload{.layout = p::EnvironmentLayout::Strip6x1, .images = {}, .exposure_stops = -1.0f};
  upload.images.push_back(
      p::EnvironmentImage{.format = p::ImageFormat::RadianceHdr, .width = 96, .height = 16, .data = hdr});
  std::optional<p::RenderedFrame> from_hdr;
  ASSERT_NO_FATAL_FAILURE(upload_then_render(c, upload, view, 2, from_hdr));

  io::DecodeOptions options;
  options.tone.exposure_stops = -1.0f;
  const Image mapped = io::decode_image(hdr.data(), hdr.size(), "strip", options).value();
  p::UploadEnvironment raw{.layout = p::EnvironmentLayout::Strip6x1};
  raw.images.push_back(raw_image(mapped));
  std::optional<p::RenderedFrame> from_raw;
  ASSERT_NO_FATAL_FAILURE(upload_then_render(c, raw, view, 4, from_raw));
  EXPECT_EQ(from_hdr->inline_data, from_raw->inline_data);

  upload.exposure_stops = 2.0f;
  std::optional<p::RenderedFrame> brighter;
  ASSERT_NO_FATAL_FAILURE(upload_then_render(c, upload, view, 6, brighter));
  EXPECT_NE(brighter->inline_data, from_hdr->inline_data);

  // Cut short: refused, and the environment is the last good one.
  upload.images[0].data.resize(hdr.size() - 40);
  ASSERT_TRUE(c.send(upload, 8));
  p::ErrorReply e;
  ASSERT_NO_FATAL_FAILURE(next_error_reply(c, e));
  EXPECT_EQ(e.code, p::ErrorCode::ImageDecodeFailed);
  EXPECT_EQ(e.message.rfind("upload_environment.images[0]: Radiance HDR: truncated", 0), 0u) << e.message;
  std::optional<p::RenderedFrame> after;
  ASSERT_NO_FATAL_FAILURE(render(c, view, 9, after));
  EXPECT_EQ(after->inline_data, brighter->inline_data);

  // Version 1: format 2 is unknown there, exactly like format 9.
  std::optional<TestClient> old_conn = TestClient::connect(daemon_.socket());
  ASSERT_TRUE(old_conn);
  TestClient& old = *old_conn;
  ASSERT_TRUE(old.send(p::Hello{.min_version = 1, .max_version = 1, .client_name = "v1"}, 1));
  ASSERT_TRUE(old.expect<p::HelloReply>(1));
  std::vector<uint8_t> bytes = p::encode(raw, 10);
  bytes[p::kHeaderSize + 8] = 2;
  ASSERT_TRUE(old.send_raw(bytes));
  ASSERT_NO_FATAL_FAILURE(next_error_reply(old, e));
  EXPECT_EQ(e.code, p::ErrorCode::InvalidField);
  EXPECT_EQ(e.message, "upload_environment: images[0].format = 2 is not a known value");
  EXPECT_TRUE(pings(old, 11));
}

}  // namespace
}  // namespace envmap::server
