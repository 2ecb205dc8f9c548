// The C++ client against a running envmapd on software GL: negotiation (version 2, and version 1
// still served), the three ways a frame can travel, UV buffers against the geometry library, stats,
// resources and released memfd frames, and daemon errors passed through verbatim.
#include <gtest/gtest.h>

#include <cmath>

#include "client_test_support.h"
#include "geometry/image.h"
#include "geometry/scene.h"
#include "geometry/uv_generator.h"
#include "gl/renderer.h"
#include "protocol/codec.h"

namespace envmapd {
namespace {

namespace p = envmap::protocol;

class ClientDaemon : public testing::SharedDaemonTest {
 protected:
  Client hello_client() {
    Expected<Client> c = Client::connect(daemon_->endpoint());
    EXPECT_TRUE(c) << c.error().describe();
    Expected<p::HelloReply> h = c->hello("client_daemon_test");
    EXPECT_TRUE(h) << h.error().describe();
    return std::move(c).value();
  }
};

const p::Render kPose{
    .eye = {0.6f, 1.2f, 3.2f}, .target = {0, 0, 0}, .vertical_fov_deg = 50.0f, .width = 96, .height = 72};

TEST_F(ClientDaemon, HelloNegotiatesTheNewestCommonVersionAndAnnouncesCapabilities) {
  Expected<Client> c = Client::connect(daemon_->endpoint());
  ASSERT_TRUE(c) << c.error().describe();
  EXPECT_TRUE(c->fds_allowed());
  EXPECT_EQ(c->hello_reply(), nullptr);
  Expected<p::HelloReply> h = c->hello("test");
  ASSERT_TRUE(h) << h.error().describe();
  EXPECT_GE(h->version, 1u);  // 2, unless the daemon speaks only version 1
  EXPECT_LE(h->version, p::kMaxProtocolVersion);
  EXPECT_EQ(c->protocol_version(), h->version);
  EXPECT_NE(std::find(h->capabilities.modes.begin(), h->capabilities.modes.end(), p::RenderMode::AtlasProj),
            h->capabilities.modes.end());
  EXPECT_NE(std::find(h->capabilities.deliveries.begin(), h->capabilities.deliveries.end(), p::Delivery::Memfd),
            h->capabilities.deliveries.end());
  ASSERT_NE(c->hello_reply(), nullptr);
  EXPECT_EQ(c->hello_reply()->server_description, h->server_description);
}

TEST_F(ClientDaemon, RawPngAndMemfdFramesCarryTheSamePixels) {
  Client c = hello_client();
  Expected<Frame> raw = c.render(kPose);
  ASSERT_TRUE(raw) << raw.error().describe();
  EXPECT_FALSE(raw->image.mapped());
  ASSERT_EQ(raw->image.size(), size_t{96} * 72 * 4);
  EXPECT_EQ(raw->info.width, 96u);
  EXPECT_EQ(raw->info.mode, p::RenderMode::AtlasProj);

  p::Render png_request = kPose;
  png_request.format = p::ImageFormat::Png;
  Expected<Frame> png = c.render(png_request);
  ASSERT_TRUE(png) << png.error().describe();
  envmap::Result<envmap::Image> decoded = envmap::decode_png(png->image.bytes().data(), png->image.size());
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_TRUE(
      std::equal(decoded->rgba.begin(), decoded->rgba.end(), raw->image.bytes().begin(), raw->image.bytes().end()));

  p::Render memfd_request = kPose;
  memfd_request.delivery = p::Delivery::Memfd;
  Expected<Frame> memfd = c.render(memfd_request);
  ASSERT_TRUE(memfd) << memfd.error().describe();
  EXPECT_TRUE(memfd->image.mapped());
  EXPECT_EQ(memfd->info.delivery, p::Delivery::Memfd);
  ASSERT_EQ(memfd->image.size(), raw->image.size());
  EXPECT_TRUE(std::equal(memfd->image.bytes().begin(), memfd->image.bytes().end(), raw->image.bytes().begin()));
}

// Renders sent ahead: each take_frame gets its own pose's frame (memfd, released after use), the
// frames whatever the order they are taken in, with other calls between; and the bound on renders
// outstanding is the client's, refused before anything is sent.
TEST_F(ClientDaemon, RendersSentAheadAreTakenByTheirIds) {
  Client c = hello_client();
  auto pose_at = [](float x) {
    p::Render r = kPose;
    r.eye.x = x;
    r.delivery = p::Delivery::Memfd;
    return r;
  };
  auto pixels = [](const Frame& f) { return std::vector<uint8_t>(f.image.bytes().begin(), f.image.bytes().end()); };
  std::vector<std::vector<uint8_t>> blocking;
  for (float x : {0.5f, 0.6f, 0.7f}) {
    Expected<Frame> f = c.render(pose_at(x));
    ASSERT_TRUE(f) << f.error().describe();
    blocking.push_back(pixels(*f));
    if (c.protocol_version() >= 2) {
      ASSERT_TRUE(c.release_frame(f->info.sequence));
    }
  }
  // Keeping one ahead, as a client drawing frames does: send the next, then take the last.
  Expected<uint64_t> first = c.send_render(pose_at(0.5f));
  ASSERT_TRUE(first) << first.error().describe();
  uint64_t ahead = first.value();
  int taken = 0;
  for (float x : {0.6f, 0.7f}) {
    Expected<uint64_t> next = c.send_render(pose_at(x));
    ASSERT_TRUE(next) << next.error().describe();
    Expected<Frame> f = c.take_frame(ahead);
    // The daemon drops a render still pending when the next arrives (superseded): a frame or that.
    if (f) {
      EXPECT_EQ(pixels(*f), blocking[static_cast<size_t>(taken)]) << "frame " << taken;
      if (c.protocol_version() >= 2) {
        ASSERT_TRUE(c.release_frame(f->info.sequence));
      }
    } else {
      EXPECT_EQ(f.error().code, p::ErrorCode::Superseded) << f.error().describe();
    }
    ++taken;
    ahead = next.value();
  }
  // A ping between sending and taking: the frame that arrives meanwhile is kept for take_frame.
  Expected<uint64_t> pinged = c.ping(7);
  ASSERT_TRUE(pinged) << pinged.error().describe();
  Expected<Frame> last = c.take_frame(ahead);
  ASSERT_TRUE(last) << last.error().describe();
  EXPECT_EQ(pixels(*last), blocking[2]);
  EXPECT_FALSE(c.take_frame(ahead)) << "a frame is taken once";

  std::vector<uint64_t> ids;
  for (size_t i = 0; i < Client::kMaxRendersAhead; ++i) {
    Expected<uint64_t> id = c.send_render(kPose);
    ASSERT_TRUE(id) << id.error().describe();
    ids.push_back(id.value());
  }
  Expected<uint64_t> too_many = c.send_render(kPose);
  ASSERT_FALSE(too_many);
  EXPECT_EQ(too_many.error().kind, ErrorKind::Usage);
  for (auto it = ids.rbegin(); it != ids.rend(); ++it) {  // taken newest first: kept in any order
    Expected<Frame> f = c.take_frame(*it);
    if (!f) {
      EXPECT_EQ(f.error().code, p::ErrorCode::Superseded) << f.error().describe();
    }
  }
  EXPECT_TRUE(c.is_open());
}

TEST_F(ClientDaemon, UvBufferMatchesTheGeometryGenerator) {
  Client c = hello_client();
  const p::GetUvs request{.eye = {0.6f, 1.2f, 3.2f},
                          .cull_backfaces = true,
                          .uv_kind = p::UvKind::Both,
                          .face_size = testing::kFaceSize,
                          .gutter = 2};
  Expected<p::UvBufferReply> uvs = c.get_uvs(request);
  ASSERT_TRUE(uvs) << uvs.error().describe();

  // The daemon's default object: the scene's sphere, tessellated as the daemon does it.
  const envmap::Scene scene = envmap::make_default_scene(testing::kFaceSize);
  envmap::Result<envmap::gl::MirrorGeometry> mirror =
      envmap::gl::mirror_geometry(scene.mirror, testing::kSphereTriangles);
  ASSERT_TRUE(mirror) << mirror.error().message;
  envmap::UvGenerator generator;
  envmap::UvBuffer direct;
  envmap::UvOptions options;
  options.layout.face_size = testing::kFaceSize;
  options.layout.gutter = 2;
  options.cull_backfaces = true;
  ASSERT_TRUE(generator.generate(mirror->mesh, mirror->transform, {0.6f, 1.2f, 3.2f}, options, direct));

  ASSERT_EQ(uvs->vertices.size(), direct.vertices.size());
  ASSERT_EQ(uvs->indices.size(), direct.indices.size());
  EXPECT_EQ(uvs->indices, direct.indices);
  EXPECT_EQ(uvs->counters.triangles_out, direct.stats.triangles_out);
  EXPECT_EQ(uvs->counters.culled, direct.stats.culled);
  for (size_t f = 0; f < 6; ++f) {
    EXPECT_EQ(uvs->faces[f].first_index, direct.faces[f].first_index);
    EXPECT_EQ(uvs->faces[f].index_count, direct.faces[f].index_count);
  }
  float worst = 0.0f;
  for (size_t i = 0; i < direct.vertices.size(); ++i) {
    const p::UvVertex& a = uvs->vertices[i];
    const envmap::UvVertex& b = direct.vertices[i];
    ASSERT_EQ(a.face, b.face) << "vertex " << i;
    worst = std::max({worst, std::abs(a.uv.x - b.uv.x), std::abs(a.uv.y - b.uv.y), std::abs(a.uvq.x - b.uvq.x),
                      std::abs(a.uvq.y - b.uvq.y), std::abs(a.uvq.z - b.uvq.z), std::abs(a.position.x - b.position.x)});
  }
  EXPECT_LT(worst, 1e-5f);
}

TEST_F(ClientDaemon, StatsCountWhatThisClientDid) {
  Client c = hello_client();
  Expected<p::StatsReply> before = c.stats();
  ASSERT_TRUE(before) << before.error().describe();
  ASSERT_TRUE(c.render(kPose));
  Expected<uint64_t> pong = c.ping(0xfeedULL);
  ASSERT_TRUE(pong);
  EXPECT_EQ(pong.value(), 0xfeedULL);
  Expected<p::StatsReply> after = c.stats();
  ASSERT_TRUE(after);
  EXPECT_EQ(after->frames_rendered, before->frames_rendered + 1);
  EXPECT_GE(after->requests_total, before->requests_total + 3);
  EXPECT_GE(after->clients_connected, 1u);
}

TEST_F(ClientDaemon, DaemonErrorsComeThroughVerbatimAndTheConnectionStaysUsable) {
  Expected<Client> c = Client::connect(daemon_->endpoint());
  ASSERT_TRUE(c);
  // Before hello: hello_required, and the connection stays open for a hello (SPEC.md §8).
  Expected<uint64_t> early = c->ping(1);
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().kind, ErrorKind::Daemon);
  EXPECT_EQ(early.error().code, p::ErrorCode::HelloRequired);
  ASSERT_TRUE(c->hello());

  p::Render bad = kPose;
  bad.width = 0;
  Expected<Frame> refused = c->render(bad);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().kind, ErrorKind::Daemon);
  EXPECT_EQ(refused.error().code, p::ErrorCode::InvalidField);
  EXPECT_EQ(refused.error().failed_type, static_cast<uint16_t>(p::MessageType::Render));
  // The daemon's decoder and this process's validator are the same library: the daemon's message
  // is exactly what validate() says, so anything the client changed would show.
  std::optional<p::MessageError> expected = p::validate(bad);
  ASSERT_TRUE(expected);
  EXPECT_EQ(refused.error().message,
            p::make_error_reply(*expected, static_cast<uint16_t>(p::MessageType::Render)).message);
  EXPECT_TRUE(c->is_open());
  EXPECT_TRUE(c->ping(2));

  Expected<Done> stale = c->release_mesh({.index = 0, .generation = 7});
  ASSERT_FALSE(stale);
  EXPECT_EQ(stale.error().kind, ErrorKind::Daemon);
  EXPECT_FALSE(stale.error().message.empty());
}

TEST_F(ClientDaemon, AVersionOneClientIsStillServed) {
  ClientOptions v1;
  v1.versions = {1, 1};
  Expected<Client> c = Client::connect(daemon_->endpoint(), v1);
  ASSERT_TRUE(c) << c.error().describe();
  Expected<p::HelloReply> h = c->hello("client_daemon_test v1");
  ASSERT_TRUE(h) << h.error().describe();
  EXPECT_EQ(h->version, 1u);
  Expected<p::ResourcesReply> r = c->resources();  // a version 2 call: refused here, nothing sent
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::Usage);
  p::Render memfd = kPose;
  memfd.delivery = p::Delivery::Memfd;
  for (int i = 0; i < 6; ++i) {  // more than a connection may have in flight: reading them releases them
    Expected<Frame> f = c->render(memfd);
    ASSERT_TRUE(f) << f.error().describe();
  }
  EXPECT_TRUE(c->ping(3));
}

TEST_F(ClientDaemon, VersionTwoResourcesAndReleasedMemfdFrames) {
  Client c = hello_client();
  if (c.protocol_version() < 2) GTEST_SKIP() << "the daemon speaks only version 1";
  Expected<p::ResourcesReply> r = c.resources();
  ASSERT_TRUE(r) << r.error().describe();
  EXPECT_GE(r->max_memfd_frames, 1u);
  EXPECT_GE(r->clients_connected, 1u);
  p::Render memfd = kPose;
  memfd.delivery = p::Delivery::Memfd;
  for (uint32_t i = 0; i < 2 * r->max_memfd_frames; ++i) {  // twice the bound: each is released
    Expected<Frame> f = c.render(memfd);
    ASSERT_TRUE(f) << f.error().describe();
    const uint64_t sequence = f->info.sequence;
    f->image = FrameImage{};  // unmap, then release (SPEC.md §6.1)
    Expected<Done> released = c.release_frame(sequence);
    ASSERT_TRUE(released) << released.error().describe();
  }
  EXPECT_TRUE(c.ping(4));
}

}  // namespace
}  // namespace envmapd

namespace envmapd {
namespace {

class ClientAtlas : public testing::SharedDaemonTest {};

TEST_F(ClientAtlas, InlineAndMemfdAtlasesAgreeAndWaitingForNoEventKeepsTheConnection) {
  Expected<Client> c = Client::connect(daemon_->endpoint());
  ASSERT_TRUE(c) << c.error().describe();
  ASSERT_TRUE(c->hello("client_atlas_test"));
  Expected<Atlas> raw = c->get_atlas({.format = p::ImageFormat::RawRgba8});
  ASSERT_TRUE(raw) << raw.error().describe();
  const p::AtlasExtent extent = raw->info.extent();
  ASSERT_EQ(raw->image.size(), extent.width * extent.height * 4);
  Expected<Atlas> mapped = c->get_atlas({.format = p::ImageFormat::RawRgba8, .delivery = p::Delivery::Memfd});
  ASSERT_TRUE(mapped) << mapped.error().describe();
  EXPECT_TRUE(mapped->image.mapped());
  EXPECT_TRUE(std::equal(raw->image.bytes().begin(), raw->image.bytes().end(), mapped->image.bytes().begin(),
                         mapped->image.bytes().end()));
  const uint64_t sequence = mapped->info.sequence;
  mapped->image = FrameImage{};
  EXPECT_TRUE(c->release_frame(sequence));
  ASSERT_TRUE(c->subscribe(p::kAllEvents));
  Expected<std::optional<p::Event>> none = c->wait_event(std::chrono::milliseconds(200));
  ASSERT_TRUE(none) << none.error().describe();
  EXPECT_FALSE(none->has_value());
  Expected<uint64_t> pong = c->ping(9);
  ASSERT_TRUE(pong) << pong.error().describe();
  EXPECT_EQ(pong.value(), 9u);
}

TEST_F(ClientAtlas, AVersionOneSessionRefusesTheVersionTwoCallsLocally) {
  ClientOptions v1;
  v1.versions = {1, 1};
  Expected<Client> c = Client::connect(daemon_->endpoint(), v1);
  ASSERT_TRUE(c) << c.error().describe();
  ASSERT_TRUE(c->hello("client_atlas_v1"));
  Expected<Atlas> a = c->get_atlas();
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().kind, ErrorKind::Usage);
  EXPECT_FALSE(c->subscribe(1));
  Expected<Frame> f = c->render(kPose);
  ASSERT_TRUE(f) << f.error().describe();
  EXPECT_FALSE(f->info.environment_generation);
}

}  // namespace
}  // namespace envmapd
