// The daemon's resource model end to end (SPEC.md §10): the envmapd binary on llvmpipe with a small
// budget and short timeouts, driven by raw protocol clients. Each test checks one promise: an error
// frame instead of a silent close, refusals from the header, ownership of meshes, memfd flow control,
// work off the event loop, SIGTERM during a long job. The hostile-load suite (tests/hostile) measures
// the same under load; these are the quick, exact checks.
#include <gtest/gtest.h>
#include <sys/mman.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include <cstring>
#include <random>

#include <glm/geometric.hpp>

#include "daemon_fixture.h"
#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"
#include "geometry/uv_watertight.h"

namespace envmap::server {
namespace {

using namespace std::chrono_literals;
using testing::DaemonProcess;
using testing::Received;
using testing::TestClient;
namespace p = protocol;

const std::vector<std::string> kArgs = {"--backend",
                                        "egl-surfaceless",
                                        "--face-size",
                                        "64",
                                        "--sphere-triangles",
                                        "800",
                                        "--memory-budget",
                                        "96M",
                                        "--hello-timeout-ms",
                                        "400",
                                        "--max-connections-per-peer",
                                        "3",
                                        "--max-memfd-frames",
                                        "2",
                                        "--stall-timeout-ms",
                                        "3000"};

std::vector<uint8_t> header_bytes(uint16_t type, uint32_t body, uint64_t id) {
  std::vector<uint8_t> b = {'E', 'M', 'A', 'P'};
  auto put = [&](uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  put(1, 2), put(type, 2), put(0, 4), put(body, 4), put(id, 8);
  return b;
}

uint64_t rss_bytes(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      uint64_t kib = 0;
      in >> kib;
      return kib * 1024;
    }
    std::getline(in, key);
  }
  return 0;
}

std::optional<p::ErrorReply> expect_error(TestClient& c, uint64_t id, std::chrono::milliseconds timeout = 20000ms) {
  std::optional<Received> r = c.receive(timeout);
  if (!r || !r->reply || r->header.request_id != id) return std::nullopt;
  if (auto* e = std::get_if<p::ErrorReply>(&*r->reply)) return *e;
  return std::nullopt;
}

class Resources : public testing::DaemonTest {
 protected:
  Resources() : DaemonTest(kArgs, "resources") {}
  bool pings(TestClient& c, uint64_t id) {
    return c.send(p::Ping{.payload = id}, id) && c.expect<p::Pong>(id).has_value();
  }
};

TEST_F(Resources, ASilentConnectionIsToldItMustSayHelloThenClosed) {
  std::optional<TestClient> c = TestClient::connect(daemon_.socket());
  ASSERT_TRUE(c);
  std::optional<p::ErrorReply> e = expect_error(*c, 0, 5000ms);
  ASSERT_TRUE(e) << daemon_.log_text();
  EXPECT_EQ(e->code, p::ErrorCode::HelloRequired) << e->message;
  EXPECT_FALSE(c->receive(2000ms)) << "closed after the error";
}

TEST_F(Resources, PastThePeerLimitANewConnectionGetsBusyThenClose) {
  std::vector<TestClient> held;
  for (int i = 0; i < 3; ++i) held.push_back(client());
  std::optional<TestClient> fourth = TestClient::connect(daemon_.socket());
  ASSERT_TRUE(fourth);
  std::optional<p::ErrorReply> e = expect_error(*fourth, 0, 5000ms);
  ASSERT_TRUE(e) << daemon_.log_text();
  EXPECT_EQ(e->code, p::ErrorCode::Busy);
  EXPECT_NE(e->message.find("max_connections_per_peer"), std::string::npos) << e->message;
  EXPECT_TRUE(pings(held[0], 7)) << "the connections already in are served";
}

TEST_F(Resources, AnOversizedBodyOfASmallTypeIsRefusedFromItsHeaderAndNotStored) {
  TestClient c = client();
  const uint64_t rss_before = rss_bytes(daemon_.pid());
  constexpr uint32_t kBody = 64u << 20;
  ASSERT_TRUE(c.send_raw(header_bytes(static_cast<uint16_t>(p::MessageType::Ping), kBody, 5)));
  std::optional<p::ErrorReply> e = expect_error(c, 5, 5000ms);
  ASSERT_TRUE(e) << "answered before the body is sent";
  EXPECT_EQ(e->code, p::ErrorCode::LimitExceeded) << e->message;
  const std::vector<uint8_t> chunk(1 << 20, 0);
  for (uint32_t sent = 0; sent < kBody; sent += chunk.size()) ASSERT_TRUE(c.send_raw(chunk));
  EXPECT_TRUE(pings(c, 6)) << "the body was read past; the connection is in step again";
  EXPECT_LT(rss_bytes(daemon_.pid()), rss_before + (16u << 20)) << "64 MiB went by without being stored";
}

TEST_F(Resources, AnUploadThePeersShareCannotTakeIsRefusedAtOnce) {
  // 96 MiB budget: a peer's meshes may hold a quarter, 24 MiB.
  TestClient v2 = client();
  const uint32_t body = 40u << 20;
  ASSERT_TRUE(v2.send_raw(header_bytes(static_cast<uint16_t>(p::MessageType::UploadMesh), body, 9)));
  std::optional<p::ErrorReply> e = expect_error(v2, 9, 5000ms);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::OverBudget) << e->message;
  TestClient v1 = client(1);
  ASSERT_TRUE(v1.send_raw(header_bytes(static_cast<uint16_t>(p::MessageType::UploadMesh), body, 10)));
  e = expect_error(v1, 10, 5000ms);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::Busy) << "version 1 has no over_budget";
}

p::UploadMesh triangle() {
  return p::UploadMesh{.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
                       .normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}},
                       .indices = {0, 1, 2}};
}

TEST_F(Resources, AMeshOfJaggedNormalsGetsTheBufferTheBudgetCanHold) {
  // A closed 960-triangle sphere whose normals are random unit vectors (a scan with broken normals):
  // its buffer is many times the smooth-mesh estimate, far below the budget. It is served, whole.
  Result<Mesh> sphere = make_uv_sphere({.rings = 16, .segments = 32});
  ASSERT_TRUE(sphere);
  std::mt19937 rng(28);
  std::normal_distribution<float> g;
  p::UploadMesh up;
  for (size_t v = 0; v < sphere->vertex_count(); ++v) {
    const glm::vec3 x = sphere->positions[v];
    glm::vec3 n(g(rng), g(rng), g(rng));
    n = glm::normalize(n);
    up.positions.push_back({x.x, x.y, x.z});
    up.normals.push_back({n.x, n.y, n.z});
  }
  up.indices = sphere->indices;
  ASSERT_EQ(up.indices.size(), 3u * 960u);
  TestClient c = client();
  ASSERT_TRUE(c.send(up, 2));
  std::optional<p::MeshUploaded> id = c.expect<p::MeshUploaded>(2);
  ASSERT_TRUE(id) << daemon_.log_text();
  ASSERT_TRUE(c.send(p::SelectScene{.object = id->mesh, .room = p::RoomKind::None, .room_half_size = 0.0f}, 3));
  ASSERT_TRUE(c.expect<p::Ack>(3)) << daemon_.log_text();
  ASSERT_TRUE(c.send(p::GetUvs{.cull_backfaces = false, .face_size = 64, .gutter = 2}, 4));
  std::optional<Received> r = c.receive(20000ms);
  ASSERT_TRUE(r && r->reply) << daemon_.log_text();
  if (auto* e = std::get_if<p::ErrorReply>(&*r->reply)) FAIL() << e->message;
  auto* uv = std::get_if<p::UvBufferReply>(&*r->reply);
  ASSERT_TRUE(uv);
  const size_t estimate = estimate_uv_buffer(*sphere, UvOptions{}).vertices;
  EXPECT_GT(uv->vertices.size(), 4 * estimate) << "past the estimate's caps";
  UvBuffer b;
  b.layout.face_size = 64;
  b.vertices.resize(uv->vertices.size());
  std::memcpy(b.vertices.data(), uv->vertices.data(), b.vertices.size() * sizeof(UvVertex));
  b.indices = uv->indices;
  for (size_t f = 0; f < 6; ++f) b.faces[f] = FaceRange{uv->faces[f].first_index, uv->faces[f].index_count};
  const WatertightReport w = check_watertight(b);
  EXPECT_TRUE(w.watertight()) << w.summary();
  EXPECT_TRUE(pings(c, 5));
}

TEST_F(Resources, MeshesBelongToTheConnectionThatUploadedThem) {
  std::optional<p::MeshId> id;
  TestClient other = client();
  TestClient v1 = client(1);
  {
    TestClient owner = client();
    ASSERT_TRUE(owner.send(triangle(), 2));
    std::optional<p::MeshUploaded> up = owner.expect<p::MeshUploaded>(2);
    ASSERT_TRUE(up) << daemon_.log_text();
    id = up->mesh;
    ASSERT_TRUE(other.send(p::ReleaseMesh{.mesh = *id}, 3));
    std::optional<p::ErrorReply> e = expect_error(other, 3);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code, p::ErrorCode::NotOwner);
    ASSERT_TRUE(v1.send(p::ReleaseMesh{.mesh = *id}, 4));
    e = expect_error(v1, 4);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code, p::ErrorCode::UnknownMeshId) << "version 1 has no not_owner";
    ASSERT_TRUE(owner.send(p::SelectScene{.object = *id, .room = p::RoomKind::None, .room_half_size = 0.0f}, 5));
    EXPECT_TRUE(owner.expect<p::Ack>(5));
  }
  // The owner is gone: so is its mesh (the scene keeps its own copy and still renders).
  for (int attempt = 0; attempt < 100; ++attempt) {
    ASSERT_TRUE(
        other.send(p::SelectScene{.object = *id, .room = p::RoomKind::None, .room_half_size = 0.0f}, 100 + attempt));
    std::optional<Received> r = other.receive();
    ASSERT_TRUE(r && r->reply);
    if (auto* e = std::get_if<p::ErrorReply>(&*r->reply)) {
      EXPECT_EQ(e->code, p::ErrorCode::StaleMeshId) << e->message;
      return;
    }
    std::this_thread::sleep_for(20ms);  // the close may not have been seen yet
  }
  ADD_FAILURE() << "the mesh outlived its connection";
}

TEST_F(Resources, MemfdFramesInFlightAreBoundedUntilReleased) {
  TestClient c = client();
  const p::Render r{.width = 64, .height = 48, .delivery = p::Delivery::Memfd};
  std::vector<uint64_t> sequences;
  for (uint64_t id = 10; id < 12; ++id) {
    ASSERT_TRUE(c.send(r, id));
    std::optional<p::RenderedFrame> f = c.expect<p::RenderedFrame>(id);
    ASSERT_TRUE(f) << daemon_.log_text();
    sequences.push_back(f->sequence);
  }
  ASSERT_TRUE(c.send(r, 12));
  EXPECT_FALSE(c.receive(700ms)) << "two frames in flight (--max-memfd-frames 2): the third render waits";
  ASSERT_TRUE(c.send(p::GetResources{}, 13));
  std::optional<p::ResourcesReply> res = c.expect<p::ResourcesReply>(13);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->memfd_frames_in_flight, 2u);
  EXPECT_EQ(res->max_memfd_frames, 2u);
  EXPECT_GE(res->memfd_bytes, 2u * 64 * 48 * 4);
  ASSERT_TRUE(c.send(p::ReleaseFrame{.sequence = sequences[0]}, 14));
  // The ack and the waiting frame, in either order.
  bool acked = false, framed = false;
  for (int i = 0; i < 2; ++i) {
    std::optional<Received> got = c.receive();
    ASSERT_TRUE(got && got->reply);
    acked |= got->header.request_id == 14 && std::holds_alternative<p::Ack>(*got->reply);
    framed |= got->header.request_id == 12 && std::holds_alternative<p::RenderedFrame>(*got->reply);
  }
  EXPECT_TRUE(acked && framed);
  ASSERT_TRUE(c.send(p::ReleaseFrame{.sequence = 999999}, 15));
  std::optional<p::ErrorReply> e = expect_error(c, 15);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::InvalidField);
}

TEST_F(Resources, AVersion1ClientReleasesAFrameByReadingIt) {
  TestClient c = client(1);
  const p::Render r{.width = 32, .height = 32, .delivery = p::Delivery::Memfd};
  for (uint64_t id = 20; id < 26; ++id) {
    ASSERT_TRUE(c.send(r, id));
    EXPECT_TRUE(c.expect<p::RenderedFrame>(id)) << "frame " << id << ": read, so released";
  }
}

// What shows the trace runs off the event loop is the order of the answers, not their speed (the
// suites share the machine): five pings answered one after the other while the trace is still running,
// which its answer proves: superseded by the newer pose sent after them, not a frame.
TEST_F(Resources, PingsAreAnsweredDuringALongTraceAndItStopsOnANewerPose) {
  TestClient tracer = client();
  TestClient pinger = client();
  ASSERT_TRUE(tracer.send(p::Render{.width = 2048, .height = 2048, .mode = p::RenderMode::Raytrace}, 2));
  std::this_thread::sleep_for(100ms);
  for (uint64_t id = 10; id < 15; ++id) ASSERT_TRUE(pings(pinger, id)) << "ping " << id << " during the trace";
  ASSERT_TRUE(tracer.send(p::Render{.width = 16, .height = 16, .mode = p::RenderMode::Raytrace}, 3));
  std::optional<p::ErrorReply> e = expect_error(tracer, 2, 60000ms);
  ASSERT_TRUE(e) << "the long trace, still running after the pings, is stopped by the newer pose";
  EXPECT_EQ(e->code, p::ErrorCode::Superseded);
  EXPECT_TRUE(tracer.expect<p::RenderedFrame>(3));
}

// "Promptly" as an outcome, not a time: the running 2048² trace (the largest this fixture's 96 MiB
// budget takes: a 4096² one is refused over_budget up front) is cancelled and answered shutting_down
// (a daemon that let it finish would send its frame, or still be tracing when stop() gives up and
// kills it: no exit status 0), and the daemon exits 0.
TEST_F(Resources, SigtermDuringALongTraceExitsPromptly) {
  TestClient tracer = client();
  ASSERT_TRUE(tracer.send(
      p::Render{.width = 2048, .height = 2048, .mode = p::RenderMode::Raytrace, .format = p::ImageFormat::Png}, 2));
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(daemon_.stop(SIGTERM, 30000ms), std::optional<int>(0)) << daemon_.log_text();
  std::optional<p::ErrorReply> e = expect_error(tracer, 2, 5000ms);
  ASSERT_TRUE(e) << "the trace's request is answered before the close";
  EXPECT_EQ(e->code, p::ErrorCode::ShuttingDown) << e->message;
}

TEST_F(Resources, ARawInlineFrameCountsItsPaddingAndAnOversizeOneIsAnError) {
  DaemonProcess small;
  std::string why;
  std::vector<std::string> args = kArgs;
  args.insert(args.end(), {"--max-frame-bytes", "4100"});
  ASSERT_TRUE(small.start(args, why)) << why;
  std::optional<TestClient> c = TestClient::connect(small.socket());
  ASSERT_TRUE(c && c->hello());
  // 999 x 1 x 4 = 3996 bytes, padded to 4000, plus 104: 4104 > 4100.
  ASSERT_TRUE(c->send(p::Render{.width = 999, .height = 1}, 2));
  std::optional<p::ErrorReply> e = expect_error(*c, 2);
  ASSERT_TRUE(e) << small.log_text();
  EXPECT_EQ(e->code, p::ErrorCode::LimitExceeded) << e->message;
  ASSERT_TRUE(c->send(p::Ping{.payload = 3}, 3));
  EXPECT_TRUE(c->expect<p::Pong>(3)) << "the connection stays";
  EXPECT_EQ(small.stop(SIGTERM), std::optional<int>(0));
}

TEST_F(Resources, GetResourcesReportsTheBudgetAndTheLimits) {
  TestClient c = client();
  ASSERT_TRUE(c.send(p::GetResources{}, 2));
  std::optional<p::ResourcesReply> r = c.expect<p::ResourcesReply>(2);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->memory_budget, 96u << 20);
  EXPECT_GT(r->scene_bytes, 0u) << "the default scene is counted";
  EXPECT_LE(r->memory_used, r->memory_budget);
  EXPECT_EQ(r->hello_timeout_ms, 400u);
  EXPECT_EQ(r->max_connections_per_peer, 3u);
  EXPECT_EQ(r->peer_connections, 1u);
  TestClient v1 = client(1);
  ASSERT_TRUE(v1.send(p::GetResources{}, 3));
  std::optional<p::ErrorReply> e = expect_error(v1, 3);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::UnknownMessageType) << "a version 2 message";
}

}  // namespace
}  // namespace envmap::server
