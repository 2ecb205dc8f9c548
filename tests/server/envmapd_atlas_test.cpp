// The thin-client messages of protocol version 2 end to end (SPEC.md §5.17-5.19): get_atlas and the
// environment generation that frames and UV buffers carry, subscribe and the pushed events, against
// the envmapd binary on llvmpipe. Version 1 connections must see none of it, byte for byte.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include "daemon_fixture.h"
#include "geometry/image.h"
#include "gl/atlas_image.h"

namespace envmap::server {
namespace {

using namespace std::chrono_literals;
using testing::Received;
using testing::TestClient;
namespace p = protocol;

// Faces of 64 texels and the default gutter of 2: a 3x2 atlas of 68-texel cells.
const std::vector<std::string> kArgs = {
    "--backend", "egl-surfaceless", "--face-size", "64", "--sphere-triangles", "800", "--max-memfd-frames", "2"};
constexpr uint32_t kAtlasWidth = 3 * 68, kAtlasHeight = 2 * 68;

p::UploadEnvironment solid_faces(uint8_t red) {
  p::UploadEnvironment env{.layout = p::EnvironmentLayout::SixFaces};
  for (uint8_t f = 0; f < 6; ++f) {
    std::vector<uint8_t> texels;
    for (int i = 0; i < 64 * 64; ++i) texels.insert(texels.end(), {red, static_cast<uint8_t>(40 * f), 7, 255});
    env.images.push_back({.format = p::ImageFormat::RawRgba8, .width = 64, .height = 64, .data = std::move(texels)});
  }
  return env;
}

template <class T>
std::optional<T> reply_as(const std::optional<Received>& r) {
  if (!r || !r->reply) return std::nullopt;
  if (const T* v = std::get_if<T>(&*r->reply)) return *v;
  return std::nullopt;
}

class Atlas : public testing::DaemonTest {
 protected:
  Atlas() : DaemonTest(kArgs, "atlas-test") {}
  std::optional<p::AtlasReply> atlas(TestClient& c, uint64_t id, p::ImageFormat format = p::ImageFormat::RawRgba8,
                                     p::Delivery delivery = p::Delivery::Inline, Received* raw = nullptr) {
    EXPECT_TRUE(c.send(p::GetAtlas{.format = format, .delivery = delivery}, id));
    return c.expect<p::AtlasReply>(id, raw);
  }
};

TEST_F(Atlas, IsTheRenderersLayoutWithItsFacesInTheirCells) {
  TestClient c = client();
  ASSERT_TRUE(c.send(solid_faces(200), 2));
  ASSERT_TRUE(c.expect<p::Ack>(2));
  std::optional<p::AtlasReply> a = atlas(c, 3);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->atlas_layout, p::AtlasLayout::Grid3x2);
  EXPECT_EQ(a->face_size, 64u);
  EXPECT_EQ(a->gutter, 2u);
  EXPECT_EQ(a->extent().width, kAtlasWidth);
  EXPECT_EQ(a->extent().height, kAtlasHeight);
  ASSERT_EQ(a->inline_data.size(), size_t{kAtlasWidth} * kAtlasHeight * 4);
  // Each face's centre texel in its 3x2 cell (+X -X +Y / -Y +Z -Z) is that face's colour.
  for (uint32_t f = 0; f < 6; ++f) {
    const size_t x = (f % 3) * 68 + 2 + 32, y = (f / 3) * 68 + 2 + 32;
    const uint8_t* texel = &a->inline_data[(y * kAtlasWidth + x) * 4];
    EXPECT_EQ(texel[0], 200) << "face " << f;
    EXPECT_EQ(texel[1], 40 * f) << "face " << f;
  }
  // The PNG is the same atlas.
  std::optional<p::AtlasReply> png = atlas(c, 4, p::ImageFormat::Png);
  ASSERT_TRUE(png);
  EXPECT_EQ(png->environment_generation, a->environment_generation);
  EXPECT_GT(png->inline_data.size(), 8u);
  // A UV buffer asked with the atlas's options names the same atlas and generation.
  ASSERT_TRUE(c.send(p::GetUvs{.atlas_layout = a->atlas_layout, .face_size = a->face_size, .gutter = a->gutter}, 5));
  std::optional<p::UvBufferReply> uv = c.expect<p::UvBufferReply>(5);
  ASSERT_TRUE(uv);
  EXPECT_EQ(uv->environment_generation, std::optional<uint64_t>(a->environment_generation));
  ASSERT_TRUE(c.send(p::Render{.width = 16, .height = 16}, 6));
  std::optional<p::RenderedFrame> frame = c.expect<p::RenderedFrame>(6);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->environment_generation, std::optional<uint64_t>(a->environment_generation));
  // A new environment is a new generation.
  ASSERT_TRUE(c.send(solid_faces(10), 7));
  ASSERT_TRUE(c.expect<p::Ack>(7));
  std::optional<p::AtlasReply> b = atlas(c, 8);
  ASSERT_TRUE(b);
  EXPECT_GT(b->environment_generation, a->environment_generation);
  EXPECT_EQ(b->inline_data[((2 + 32) * kAtlasWidth + 2 + 32) * 4], 10);
}

TEST_F(Atlas, MipLevelsAreTheTexturesMipChainAndStopWhereTheGutterDoes) {
  // Faces of noise-like texels, so that a box filter or a gutter taken from the wrong face shows.
  p::UploadEnvironment env{.layout = p::EnvironmentLayout::SixFaces};
  gl::CubeFaces faces;
  for (uint8_t f = 0; f < 6; ++f) {
    Image face(64, 64);
    for (size_t i = 0; i < face.rgba.size(); ++i)
      face.rgba[i] = i % 4 == 3 ? 255 : static_cast<uint8_t>((i * 2654435761u + f * 97u) >> 7);
    env.images.push_back({.format = p::ImageFormat::RawRgba8, .width = 64, .height = 64, .data = face.rgba});
    faces[f] = std::move(face);
  }
  TestClient c = client();
  ASSERT_TRUE(c.send(env, 2));
  ASSERT_TRUE(c.expect<p::Ack>(2));
  const AtlasLayout layout{.face_size = 64, .gutter = 2};
  Result<std::vector<Image>> chain = gl::build_atlas_mip_chain(faces, layout, false);
  ASSERT_TRUE(chain);
  ASSERT_EQ(chain->size(), 2u);  // gutter 2: levels 0 and 1
  for (uint32_t level = 0; level < 2; ++level) {
    for (p::Delivery delivery : {p::Delivery::Inline, p::Delivery::Memfd}) {
      ASSERT_TRUE(c.send(p::GetAtlas{.format = p::ImageFormat::RawRgba8, .delivery = delivery, .level = level}, 3));
      Received raw;
      std::optional<p::AtlasReply> a = c.expect<p::AtlasReply>(3, &raw);
      ASSERT_TRUE(a) << "level " << level;
      EXPECT_EQ(a->level, level);
      EXPECT_EQ(a->face_size, 64u);  // level 0's: what get_uvs names
      EXPECT_EQ(a->gutter, 2u);
      EXPECT_EQ(a->extent().width, kAtlasWidth >> level);
      EXPECT_EQ(a->extent().height, kAtlasHeight >> level);
      const Image& expected = chain.value()[level];
      ASSERT_TRUE(expected.is(static_cast<int>(a->extent().width), static_cast<int>(a->extent().height)));
      std::vector<uint8_t> got = a->inline_data;
      if (delivery == p::Delivery::Memfd) {
        ASSERT_TRUE(raw.fd.valid());
        got.resize(a->memfd_size);
        ASSERT_EQ(pread(raw.fd.get(), got.data(), got.size(), 0), static_cast<ssize_t>(got.size()));
        ASSERT_TRUE(c.send(p::ReleaseFrame{.sequence = a->sequence}, 4));
        ASSERT_TRUE(c.expect<p::Ack>(4));
      }
      EXPECT_TRUE(got == expected.rgba) << "level " << level << " differs from the texture's mip chain";
    }
  }
  // Level 2 would need a gutter of half a texel: refused, the connection stays usable.
  ASSERT_TRUE(c.send(p::GetAtlas{.level = 2}, 5));
  std::optional<p::ErrorReply> e = reply_as<p::ErrorReply>(c.receive());
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::LimitExceeded);
  EXPECT_NE(e->message.find("mip levels 0..1"), std::string::npos) << e->message;
  EXPECT_NE(e->message.find("gutter 2"), std::string::npos) << e->message;
  ASSERT_TRUE(c.send(p::GetAtlas{.level = 1}, 6));
  EXPECT_TRUE(c.expect<p::AtlasReply>(6));
}

TEST_F(Atlas, VersionOneConnectionsGetExactlyTheVersionOneLayouts) {
  TestClient c = client(1);
  ASSERT_TRUE(c.send(p::GetAtlas{}, 2));
  std::optional<Received> r = c.receive();
  std::optional<p::ErrorReply> e = reply_as<p::ErrorReply>(r);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::UnknownMessageType);
  ASSERT_TRUE(c.send(p::Subscribe{.events = p::kAllEvents}, 3));
  e = reply_as<p::ErrorReply>(c.receive());
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::UnknownMessageType);
  // A raw 2x1 frame: 80 bytes of fixed body and 8 of pixels, as in SPEC.md §9.2.
  ASSERT_TRUE(c.send(p::Render{.width = 2, .height = 1}, 4));
  Received raw;
  std::optional<p::RenderedFrame> frame = c.expect<p::RenderedFrame>(4, &raw);
  ASSERT_TRUE(frame);
  EXPECT_EQ(raw.header.body_length, p::kFrameFixedBodySize + 8);
  EXPECT_FALSE(frame->environment_generation);
  ASSERT_TRUE(c.send(p::GetUvs{.face_size = 64}, 5));
  std::optional<p::UvBufferReply> uv = c.expect<p::UvBufferReply>(5);
  ASSERT_TRUE(uv);  // decoded with version 1's layout: 128 bytes of fixed body
  EXPECT_FALSE(uv->environment_generation);
  // Another client's upload pushes nothing to a version 1 connection.
  TestClient other = client();
  ASSERT_TRUE(other.send(p::Subscribe{.events = p::kAllEvents}, 2));
  ASSERT_TRUE(other.expect<p::Ack>(2));
  ASSERT_TRUE(other.send(solid_faces(1), 3));
  // The uploader's own event and its ack, in either order (SPEC.md §5.19).
  const std::optional<Received> r1 = other.receive(), r2 = other.receive();
  EXPECT_TRUE((reply_as<p::Ack>(r1) && reply_as<p::Event>(r2)) || (reply_as<p::Event>(r1) && reply_as<p::Ack>(r2)));
  EXPECT_FALSE(c.receive(300ms));
}

TEST_F(Atlas, MemfdAtlasesCountAmongTheConnectionsMemfdFrames) {
  TestClient c = client();
  std::optional<p::AtlasReply> inline_atlas = atlas(c, 2);
  ASSERT_TRUE(inline_atlas);
  Received first;
  std::optional<p::AtlasReply> a = atlas(c, 3, p::ImageFormat::RawRgba8, p::Delivery::Memfd, &first);
  ASSERT_TRUE(a);
  ASSERT_TRUE(first.fd.valid());
  EXPECT_GE(a->sequence, p::kAtlasSequenceBase);
  EXPECT_EQ(a->memfd_size, inline_atlas->inline_data.size());
  ASSERT_TRUE(atlas(c, 4, p::ImageFormat::Png, p::Delivery::Memfd));
  // Two in flight (--max-memfd-frames 2): the third waits for a release, refused busy at once.
  ASSERT_TRUE(c.send(p::GetAtlas{.delivery = p::Delivery::Memfd}, 5));
  std::optional<p::ErrorReply> e = reply_as<p::ErrorReply>(c.receive());
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, p::ErrorCode::Busy);
  ASSERT_TRUE(c.send(p::ReleaseFrame{.sequence = a->sequence}, 6));
  ASSERT_TRUE(c.expect<p::Ack>(6));
  EXPECT_TRUE(atlas(c, 7, p::ImageFormat::RawRgba8, p::Delivery::Memfd));
}

TEST_F(Atlas, EventsFollowUploadsAndCoalesceForASubscriberThatDoesNotRead) {
  TestClient slow = client();
  ASSERT_TRUE(slow.send(p::Subscribe{.events = p::kAllEvents}, 2));
  ASSERT_TRUE(slow.expect<p::Ack>(2));
  // A large reply it does not read fills its socket and keeps its output queue from draining.
  ASSERT_TRUE(slow.send(p::Render{.width = 1024, .height = 1024}, 3));
  std::this_thread::sleep_for(500ms);
  TestClient writer = client();
  for (uint64_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(writer.send(solid_faces(static_cast<uint8_t>(i)), 10 + i));
    ASSERT_TRUE(writer.expect<p::Ack>(10 + i));
  }
  std::optional<p::AtlasReply> now = atlas(writer, 30);
  ASSERT_TRUE(now);
  // Now it reads: the frame, then one environment_changed with the newest generation and every face.
  ASSERT_TRUE(slow.expect<p::RenderedFrame>(3));
  std::vector<p::Event> events;
  while (std::optional<Received> r = slow.receive(500ms))
    if (std::optional<p::Event> e = reply_as<p::Event>(r)) events.push_back(*e);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, p::EventKind::EnvironmentChanged);
  EXPECT_EQ(events[0].generation, now->environment_generation);
  EXPECT_EQ(events[0].faces, p::kAllFaces);
}

TEST_F(Atlas, SighupAndSigtermAreEvents) {
  TestClient c = client();
  ASSERT_TRUE(c.send(p::Subscribe{.events = p::kAllEvents}, 2));
  ASSERT_TRUE(c.expect<p::Ack>(2));
  std::optional<p::AtlasReply> before = atlas(c, 3);
  ASSERT_TRUE(before);
  daemon_.signal(SIGHUP);
  std::optional<p::Event> env = reply_as<p::Event>(c.receive());
  std::optional<p::Event> scene = reply_as<p::Event>(c.receive());
  ASSERT_TRUE(env && scene);
  EXPECT_EQ(env->kind, p::EventKind::EnvironmentChanged);
  EXPECT_GT(env->generation, before->environment_generation);
  EXPECT_EQ(scene->kind, p::EventKind::SceneChanged);
  // Only the kinds subscribed to: after unsubscribing from scene changes, a select_scene is silent.
  ASSERT_TRUE(c.send(p::Subscribe{.events = p::event_bit(p::EventKind::ShuttingDown)}, 4));
  ASSERT_TRUE(c.expect<p::Ack>(4));
  ASSERT_TRUE(c.send(p::SelectScene{.object = p::IcosphereParams{.level = 2}}, 5));
  ASSERT_TRUE(c.expect<p::Ack>(5));
  EXPECT_FALSE(c.receive(300ms));
  EXPECT_EQ(daemon_.stop(SIGTERM), std::optional<int>(0));
  std::optional<p::Event> bye = reply_as<p::Event>(c.receive());
  ASSERT_TRUE(bye);
  EXPECT_EQ(bye->kind, p::EventKind::ShuttingDown);
  EXPECT_EQ(bye->generation, 0u);
}

}  // namespace
}  // namespace envmap::server
