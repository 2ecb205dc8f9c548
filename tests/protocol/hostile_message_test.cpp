// Well-framed but bad messages: each gets a MessageError with its documented code, and the stream
// goes on (the frame was consumed whole). Frames are built with the encoder, then patched.
#include <limits>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::body_at;
using testing::decode_encoded;
using testing::frame_of;
using testing::put_f32;
using testing::put_u32;
using testing::put_u64;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// The decoder's error code for these frame bytes; fails the test if the frame decodes.
ErrorCode code_of(const std::vector<uint8_t>& bytes, const Limits& limits = Limits{}) {
  DecodeResult<Message> decoded = decode_message(frame_of(bytes, limits), limits);
  if (decoded.ok()) {
    ADD_FAILURE() << "decoded although hostile";
    return ErrorCode::Internal;
  }
  EXPECT_FALSE(is_framing_error(decoded.error().code)) << decoded.error().detail;
  EXPECT_FALSE(decoded.error().detail.empty());
  return decoded.error().code;
}

template <class T>
ErrorCode code_of_message(const T& message, const Limits& limits = Limits{}) {
  return code_of(encode(message, 1), limits);
}

// Resizes a frame's body (keeping the header's body_length honest), as a sender with a wrong count would.
void set_body_size(std::vector<uint8_t>& bytes, size_t body_size, uint8_t fill = 0) {
  bytes.resize(kHeaderSize + body_size, fill);
  put_u32(bytes, 12, static_cast<uint32_t>(body_size));
}

// Limits as wide as the 32-bit fields allow, to reach the arithmetic past the limit checks.
Limits unlimited() {
  Limits l;
  l.max_string_bytes = l.max_image_dimension = l.max_mesh_vertices = l.max_mesh_indices = l.max_scene_triangles =
      l.max_uv_vertices = l.max_uv_indices = std::numeric_limits<uint32_t>::max();
  return l;
}

UploadMesh triangle_mesh() {
  return UploadMesh{.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                    .normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}},
                    .indices = {0, 1, 2, 0, 2, 3, 1, 2, 3}};
}

TEST(HostileMessage, UnknownTypeIsAMessageErrorAndTheStreamGoesOn) {
  std::vector<uint8_t> stream = encode(Ping{.payload = 1}, 1);
  stream[6] = 0x42;  // type 0x0042
  encode_append(Ping{.payload = 2}, 2, stream);
  const std::vector<Frame> frames = testing::frames_of(stream);
  ASSERT_EQ(frames.size(), 2u);
  DecodeResult<Message> first = decode_message(frames[0]);
  ASSERT_FALSE(first.ok());
  EXPECT_EQ(first.error().code, ErrorCode::UnknownMessageType);
  EXPECT_NE(first.error().detail.find("0x0042"), std::string::npos) << first.error().detail;
  EXPECT_TRUE(decode_message(frames[1]).ok());
}

TEST(HostileMessage, TruncatedBody) {
  std::vector<uint8_t> render = encode(Render{}, 1);
  set_body_size(render, 56);
  EXPECT_EQ(code_of(render), ErrorCode::TruncatedBody);
  std::vector<uint8_t> ping = encode(Ping{}, 1);
  set_body_size(ping, 0);
  EXPECT_EQ(code_of(ping), ErrorCode::TruncatedBody);
}

TEST(HostileMessage, TrailingGarbage) {
  std::vector<uint8_t> ping = encode(Ping{}, 1);
  set_body_size(ping, 16, 0xEE);
  EXPECT_EQ(code_of(ping), ErrorCode::TrailingBytes);
  std::vector<uint8_t> stats = encode(GetStats{}, 1);
  set_body_size(stats, 8);
  EXPECT_EQ(code_of(stats), ErrorCode::TrailingBytes);
}

TEST(HostileMessage, CountsInconsistentWithTheBody) {
  std::vector<uint8_t> mesh = encode(triangle_mesh(), 1);
  put_u32(mesh, body_at(0), 5);  // 5 vertices announced, 4 sent
  EXPECT_EQ(code_of(mesh), ErrorCode::TruncatedBody);
  mesh = encode(triangle_mesh(), 1);
  put_u32(mesh, body_at(4), 6);  // 6 indices announced, 9 sent
  EXPECT_EQ(code_of(mesh), ErrorCode::TrailingBytes);
}

TEST(HostileMessage, CountsPastTheLimits) {
  std::vector<uint8_t> mesh = encode(triangle_mesh(), 1);
  put_u32(mesh, body_at(0), Limits{}.max_mesh_vertices + 1);
  EXPECT_EQ(code_of(mesh), ErrorCode::LimitExceeded);
  Limits lowered;
  lowered.max_mesh_indices = 6;
  EXPECT_EQ(code_of_message(triangle_mesh(), lowered), ErrorCode::LimitExceeded);
  std::vector<uint8_t> hello = encode(Hello{}, 1);
  put_u32(hello, body_at(8), 0xFFFFFFFFu);  // client_name_length
  EXPECT_EQ(code_of(hello), ErrorCode::LimitExceeded);
  EXPECT_EQ(code_of_message(Render{.width = 8193}), ErrorCode::InvalidField);
}

TEST(HostileMessage, CountsWhoseByteSizesOverflow32Bits) {
  // 0x40000000 vertices of 12 bytes is 12 GiB: wraps in 32 bits, not in 64, and the body is short.
  std::vector<uint8_t> mesh = encode(triangle_mesh(), 1);
  put_u32(mesh, body_at(0), 0x40000000u);
  put_u32(mesh, body_at(4), 0xFFFFFFFFu);
  EXPECT_EQ(code_of(mesh, unlimited()), ErrorCode::TruncatedBody);
  std::vector<uint8_t> uv = encode(testing::first_sample<UvBufferReply>(), 1);
  put_u32(uv, body_at(0), 0xFFFFFFFFu);  // 48 * 2^32 bytes of vertices
  EXPECT_EQ(code_of(uv), ErrorCode::LimitExceeded);
  EXPECT_EQ(code_of(uv, unlimited()), ErrorCode::TruncatedBody);
  // Six images of 4 GiB each: their sum needs 35 bits.
  std::vector<uint8_t> env = encode(testing::first_sample<UploadEnvironment>(), 1);
  for (size_t i = 0; i < 6; ++i) put_u32(env, body_at(8 + 16 * i + 12), 0xFFFFFFFFu);
  EXPECT_EQ(code_of(env), ErrorCode::TruncatedBody);
}

TEST(HostileMessage, CountsWhoseProductsOverflow64Bits) {
  EXPECT_EQ(code_of_message(SelectScene{.object = SmoothCubeParams{.subdivisions = 0xFFFFFFFFu}}),
            ErrorCode::LimitExceeded);
  EXPECT_EQ(code_of_message(SelectScene{.object = UvSphereParams{.rings = 0xFFFFFFFFu, .segments = 0xFFFFFFFFu}},
                            unlimited()),
            ErrorCode::LimitExceeded);
  std::vector<uint8_t> frame = encode(RenderedFrame{.width = 1, .height = 1, .inline_data = {1, 2, 3, 4}}, 1);
  put_u64(frame, body_at(24), std::numeric_limits<uint64_t>::max());  // byte_length
  EXPECT_EQ(code_of(frame), ErrorCode::LimitExceeded);
  put_u64(frame, body_at(24), 1ull << 40);
  EXPECT_EQ(code_of(frame, unlimited()), ErrorCode::LimitExceeded);  // max_frame_bytes is still 512 MiB
}

TEST(HostileMessage, NonFiniteFloats) {
  EXPECT_EQ(code_of_message(Render{.eye = {kNaN, 0, 0}}), ErrorCode::NonFiniteFloat);
  EXPECT_EQ(code_of_message(Render{.vertical_fov_deg = kInf}), ErrorCode::NonFiniteFloat);
  EXPECT_EQ(code_of_message(Render{.up = {0, -kInf, 0}}), ErrorCode::NonFiniteFloat);
  SelectScene scene;
  scene.object_transform.m[13] = kNaN;
  EXPECT_EQ(code_of_message(scene), ErrorCode::NonFiniteFloat);
  EXPECT_EQ(code_of_message(SelectScene{.object = TorusParams{.major_radius = kNaN}}), ErrorCode::NonFiniteFloat);
  EXPECT_EQ(code_of_message(SelectScene{.room_half_size = kInf}), ErrorCode::NonFiniteFloat);
  UploadMesh mesh = triangle_mesh();
  mesh.positions[2].y = kNaN;
  EXPECT_EQ(code_of_message(mesh), ErrorCode::NonFiniteFloat);
  EXPECT_EQ(code_of_message(GetUvs{.eye = {0, 0, kInf}}), ErrorCode::NonFiniteFloat);
  UvBufferReply uv = testing::first_sample<UvBufferReply>();
  uv.vertices[3].uvq.z = kNaN;
  EXPECT_EQ(code_of_message(uv), ErrorCode::NonFiniteFloat);
  // A signalling NaN pattern written straight into the bytes is refused too.
  std::vector<uint8_t> render = encode(Render{}, 1);
  put_u32(render, body_at(36), 0x7F800001u);
  EXPECT_EQ(code_of(render), ErrorCode::NonFiniteFloat);
}

TEST(HostileMessage, BadEnumsBoolsReservedAndPadding) {
  std::vector<uint8_t> render = encode(Render{}, 1);
  put_u32(render, body_at(48), kRenderModeCount);  // mode
  EXPECT_EQ(code_of(render), ErrorCode::InvalidField);
  render = encode(Render{}, 1);
  put_u32(render, body_at(52), 2);  // box_projection is 0 or 1
  EXPECT_EQ(code_of(render), ErrorCode::InvalidField);
  std::vector<uint8_t> hello = encode(Hello{.client_name = "abc"}, 1);
  put_u32(hello, body_at(12), 1);  // reserved
  EXPECT_EQ(code_of(hello), ErrorCode::InvalidField);
  hello = encode(Hello{.client_name = "abc"}, 1);
  hello[body_at(16 + 3)] = 'd';  // padding after the name
  EXPECT_EQ(code_of(hello), ErrorCode::InvalidField);
  std::vector<uint8_t> scene = encode(SelectScene{}, 1);
  put_u32(scene, body_at(20), 1);  // the uv sphere's unused parameter word
  EXPECT_EQ(code_of(scene), ErrorCode::InvalidField);
  put_u32(scene, body_at(20), 0);
  put_u32(scene, body_at(0), kObjectKindCount);
  EXPECT_EQ(code_of(scene), ErrorCode::InvalidField);
  std::vector<uint8_t> error = encode(ErrorReply{.code = ErrorCode::Busy}, 1);
  put_u32(error, body_at(0), 999);
  EXPECT_EQ(code_of(error), ErrorCode::InvalidField);
}

TEST(HostileMessage, FlagsMustMatchTheMessage) {
  std::vector<uint8_t> ping = encode(Ping{}, 1);
  put_u32(ping, 8, 1u << 7);  // a reserved bit
  EXPECT_EQ(code_of(ping), ErrorCode::InvalidFlags);
  put_u32(ping, 8, kFlagFdAttached);  // an fd where none belongs
  EXPECT_EQ(code_of(ping), ErrorCode::InvalidFlags);
  std::vector<uint8_t> memfd =
      encode(RenderedFrame{.width = 2, .height = 2, .delivery = Delivery::Memfd, .memfd_size = 16}, 1);
  put_u32(memfd, 8, 0);  // memfd delivery, no fd
  EXPECT_EQ(code_of(memfd), ErrorCode::InvalidFlags);
}

TEST(HostileMessage, RequestIdZeroIsReservedForStreamErrors) {
  EXPECT_EQ(code_of(encode(Ping{}, 0)), ErrorCode::InvalidRequestId);
  EXPECT_EQ(code_of(encode(Pong{}, 0)), ErrorCode::InvalidRequestId);
  EXPECT_TRUE(decode_message(frame_of(encode(ErrorReply{.code = ErrorCode::BadMagic, .message = "x"}, 0))).ok());
}

TEST(HostileMessage, GeometryThatMakesNoSense) {
  EXPECT_EQ(code_of_message(Render{.eye = {1, 2, 3}, .target = {1, 2, 3}}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(Render{.eye = {0, 5, 0}, .target = {0, 0, 0}, .up = {0, 2, 0}}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(Render{.vertical_fov_deg = 180}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(Render{.width = 0}), ErrorCode::InvalidField);
  SelectScene projective;
  projective.object_transform.m[3] = 0.5f;
  EXPECT_EQ(code_of_message(projective), ErrorCode::InvalidField);
  SelectScene flat;
  flat.object_transform.m[10] = 0.0f;  // z scaled to nothing
  EXPECT_EQ(code_of_message(flat), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(SelectScene{.room = RoomKind::None, .room_half_size = 1}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(SelectScene{.object = TorusParams{.major_radius = 0.2f, .minor_radius = 0.3f}}),
            ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(SelectScene{.object = IcosphereParams{.level = 11}}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(SelectScene{.object = MeshId{.index = 1, .generation = 0}}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(GetUvs{.face_size = 8, .gutter = 9}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(GetUvs{.gutter = 65}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(GetUvs{.gutter = 0}), ErrorCode::InvalidField) << "no gutter: a seam at every face edge";
}

TEST(HostileMessage, MeshesThatPointOutside) {
  UploadMesh mesh = triangle_mesh();
  mesh.indices[4] = 4;
  EXPECT_EQ(code_of_message(mesh), ErrorCode::InvalidField);
  mesh = triangle_mesh();
  mesh.indices.pop_back();
  EXPECT_EQ(code_of_message(mesh), ErrorCode::InvalidField);
  mesh = triangle_mesh();
  mesh.normals[1] = {0, 0, 0};
  EXPECT_EQ(code_of_message(mesh), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(ReleaseMesh{}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(KeepMesh{}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(KeepMesh{.mesh = {.index = 3, .generation = 0}}), ErrorCode::InvalidField);
}

TEST(HostileMessage, VersionTwoMessagesKeepTheirFixedSizes) {
  EXPECT_EQ(code_of_message(ReleaseFrame{}), ErrorCode::InvalidField);  // sequence 0 names no frame
  std::vector<uint8_t> release = encode(ReleaseFrame{.sequence = 1}, 1);
  set_body_size(release, 0);
  EXPECT_EQ(code_of(release), ErrorCode::TruncatedBody);
  std::vector<uint8_t> get = encode(GetResources{}, 1);
  set_body_size(get, 8);
  EXPECT_EQ(code_of(get), ErrorCode::TrailingBytes);
  std::vector<uint8_t> resources = encode(testing::first_sample<ResourcesReply>(), 1);
  set_body_size(resources, kResourcesBodySize - 8);
  EXPECT_EQ(code_of(resources), ErrorCode::TruncatedBody);
  resources = encode(testing::first_sample<ResourcesReply>(), 1);
  set_body_size(resources, kResourcesBodySize + 8);
  EXPECT_EQ(code_of(resources), ErrorCode::TrailingBytes);
  put_u32(resources, 8, kFlagFdAttached);  // no fd with a resources reply
  set_body_size(resources, kResourcesBodySize);
  EXPECT_EQ(code_of(resources), ErrorCode::InvalidFlags);
}

TEST(HostileMessage, GetAtlasAndSubscribeFieldsAreChecked) {
  std::vector<uint8_t> get = encode(GetAtlas{}, 1);
  put_u32(get, body_at(0), 2);  // format
  EXPECT_EQ(code_of(get), ErrorCode::InvalidField);
  get = encode(GetAtlas{}, 1);
  put_u32(get, body_at(4), 2);  // delivery
  EXPECT_EQ(code_of(get), ErrorCode::InvalidField);
  get = encode(GetAtlas{}, 1);
  put_u32(get, body_at(8), kMaxAtlasLevel + 1);  // level: no atlas has a 7th
  EXPECT_EQ(code_of(get), ErrorCode::InvalidField);
  EXPECT_TRUE(decode_encoded(GetAtlas{.level = kMaxAtlasLevel}).ok());  // the daemon's atlas decides
  get = encode(GetAtlas{}, 1);
  put_u32(get, body_at(12), 1);  // reserved
  EXPECT_EQ(code_of(get), ErrorCode::InvalidField);
  get = encode(GetAtlas{}, 1);
  set_body_size(get, 24);
  EXPECT_EQ(code_of(get), ErrorCode::TrailingBytes);
  get = encode(GetAtlas{}, 1);
  set_body_size(get, 8);  // the 8-byte body of an earlier draft
  EXPECT_EQ(code_of(get), ErrorCode::TruncatedBody);
  EXPECT_EQ(code_of_message(Subscribe{.events = 8}), ErrorCode::InvalidField);  // no fourth kind
  std::vector<uint8_t> sub = encode(Subscribe{.events = 1}, 1);
  put_u32(sub, body_at(4), 1);  // reserved
  EXPECT_EQ(code_of(sub), ErrorCode::InvalidField);
  sub = encode(Subscribe{.events = 1}, 1);
  set_body_size(sub, 0);
  EXPECT_EQ(code_of(sub), ErrorCode::TruncatedBody);
  EXPECT_TRUE(decode_encoded(Subscribe{.events = 0}).ok());  // unsubscribes
}

TEST(HostileMessage, AtlasRepliesThatLie) {
  const AtlasReply good = testing::first_sample<AtlasReply>();  // 6x1, face 2, gutter 1: 24 x 4
  EXPECT_TRUE(decode_encoded(good).ok());
  std::vector<uint8_t> bytes = encode(good, 1);
  put_u32(bytes, body_at(0), 25);  // width disagrees with the layout
  EXPECT_EQ(code_of(bytes), ErrorCode::InvalidField);
  AtlasReply short_image = good;
  short_image.inline_data.resize(good.inline_data.size() - 4);
  EXPECT_EQ(code_of_message(short_image), ErrorCode::InvalidField);
  AtlasReply wide_gutter = good;
  wide_gutter.gutter = 3;  // more than face_size
  wide_gutter.inline_data.resize(size_t{wide_gutter.extent().width} * wide_gutter.extent().height * 4);
  EXPECT_EQ(code_of_message(wide_gutter), ErrorCode::InvalidField);
  AtlasReply png = good;
  png.format = ImageFormat::Png;
  png.inline_data = testing::fake_png(24, 5);  // the PNG is not the atlas's size
  EXPECT_EQ(code_of_message(png), ErrorCode::InvalidField);
  png.inline_data = testing::fake_png(24, 4);
  EXPECT_TRUE(decode_encoded(png).ok());
  AtlasReply memfd = good;
  memfd.delivery = Delivery::Memfd;
  memfd.inline_data.clear();
  memfd.memfd_size = 24 * 4 * 4;
  memfd.sequence = 5;  // a frame's sequence, not an atlas's
  EXPECT_EQ(code_of_message(memfd), ErrorCode::InvalidField);
  memfd.sequence = kAtlasSequenceBase;
  EXPECT_TRUE(decode_encoded(memfd).ok());
  bytes = encode(memfd, 1);
  put_u32(bytes, 8, 0);  // memfd delivery without the fd flag
  EXPECT_EQ(code_of(bytes), ErrorCode::InvalidFlags);
  bytes = encode(memfd, 1);
  put_u64(bytes, body_at(32), uint64_t{1} << 40);  // byte_length past max_frame_bytes
  EXPECT_EQ(code_of(bytes), ErrorCode::LimitExceeded);
}

TEST(HostileMessage, AtlasLevelsMustBeOnesTheAtlasHas) {
  EXPECT_EQ(atlas_level_count(64, 2), 2u);   // 64/2, gutter 1
  EXPECT_EQ(atlas_level_count(128, 4), 3u);  // the chain of gl/atlas_image.h's example
  EXPECT_EQ(atlas_level_count(64, 3), 1u);   // an odd gutter does not halve
  EXPECT_EQ(atlas_level_count(6, 2), 2u);    // 3-texel faces, gutter 1; 3 does not halve
  EXPECT_EQ(atlas_level_count(64, 64), 7u);  // gutter 64: levels 0..6, the most any atlas has
  EXPECT_EQ(atlas_level_count(1, 1), 1u);
  // Level 1 of a 3x2 atlas of 8-texel faces and gutter 2: faces of 4, gutters of 1, 3·6 x 2·6.
  AtlasReply level1{.face_size = 8,
                    .gutter = 2,
                    .level = 1,
                    .format = ImageFormat::RawRgba8,
                    .inline_data = testing::raw_image(18, 12, 1)};
  EXPECT_EQ(level1.extent().width, 18u);
  EXPECT_EQ(level1.extent().height, 12u);
  EXPECT_TRUE(decode_encoded(level1).ok());
  std::vector<uint8_t> bytes = encode(level1, 1);
  put_u32(bytes, body_at(0), 3 * 12);  // level 0's width with level 1
  EXPECT_EQ(code_of(bytes), ErrorCode::InvalidField);
  AtlasReply past = level1;
  past.level = 2;  // gutter 2 / 4 is no texel
  past.inline_data =
      testing::raw_image(static_cast<uint32_t>(past.extent().width), static_cast<uint32_t>(past.extent().height), 1);
  EXPECT_EQ(code_of_message(past), ErrorCode::InvalidField);
  bytes = encode(level1, 1);
  put_u32(bytes, body_at(28), kMaxAtlasLevel + 1);
  EXPECT_EQ(code_of(bytes), ErrorCode::InvalidField);
}

TEST(HostileMessage, EventsThatMakeNoSense) {
  const auto code_of_event = [](const Event& e) { return code_of(encode(e, 0)); };
  EXPECT_EQ(code_of_event(Event{.kind = EventKind::EnvironmentChanged, .faces = 0, .generation = 1}),
            ErrorCode::InvalidField);
  EXPECT_EQ(code_of_event(Event{.kind = EventKind::EnvironmentChanged, .faces = 0x40, .generation = 1}),
            ErrorCode::InvalidField);
  EXPECT_EQ(code_of_event(Event{.kind = EventKind::SceneChanged, .faces = 1}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_event(Event{.kind = EventKind::ShuttingDown, .generation = 1}), ErrorCode::InvalidField);
  std::vector<uint8_t> bytes = encode(Event{.kind = EventKind::SceneChanged}, 0);
  put_u32(bytes, body_at(0), 3);  // kind
  EXPECT_EQ(code_of(bytes), ErrorCode::InvalidField);
  bytes = encode(Event{.kind = EventKind::SceneChanged}, 0);
  set_body_size(bytes, 24);
  EXPECT_EQ(code_of(bytes), ErrorCode::TrailingBytes);
  EXPECT_EQ(code_of(encode(Event{.kind = EventKind::SceneChanged}, 1)), ErrorCode::InvalidRequestId);
}

TEST(HostileMessage, ResourcesAcceptsAnyCounterValues) {
  // Nothing in the reply constrains another field: a peak below the current use still decodes.
  ResourcesReply odd{.memory_budget = 0, .memory_used = 100, .memory_peak = 1, .idle_timeout_ms = 0};
  EXPECT_TRUE(decode_encoded(odd).ok());
  std::vector<uint8_t> all_ones = encode(ResourcesReply{}, 1);
  std::fill(all_ones.begin() + kHeaderSize, all_ones.end(), 0xFF);
  DecodeResult<Message> decoded = decode_message(frame_of(all_ones));
  ASSERT_TRUE(decoded.ok()) << decoded.error().detail;
  EXPECT_EQ(std::get<ResourcesReply>(decoded.value()).max_memfd_frames, 0xFFFFFFFFu);
}

TEST(HostileMessage, ImagesThatDisagreeWithTheirSizes) {
  const EnvironmentImage face{.width = 2, .height = 2, .data = testing::raw_image(2, 2, 0)};
  UploadEnvironment env{.layout = EnvironmentLayout::SixFaces, .images = {face, face, face, face, face, face}};
  EXPECT_FALSE(validate(env).has_value());
  env.images[3].data.pop_back();
  EXPECT_EQ(code_of_message(env), ErrorCode::InvalidField);
  env.images[3] = {.width = 4, .height = 4, .data = testing::raw_image(4, 4, 0)};
  EXPECT_EQ(code_of_message(env), ErrorCode::InvalidField);  // faces of two sizes
  env.images[3] = {.format = ImageFormat::Png, .width = 2, .height = 2, .data = testing::fake_png(2, 3)};
  EXPECT_EQ(code_of_message(env), ErrorCode::InvalidField);  // the PNG says 2x3
  env.images[3].data = {1, 2, 3};
  EXPECT_EQ(code_of_message(env), ErrorCode::InvalidField);  // not a PNG
  env.images.pop_back();
  EXPECT_EQ(code_of_message(env), ErrorCode::InvalidField);  // five faces
  const UploadEnvironment strip{.layout = EnvironmentLayout::Strip6x1,
                                .images = {{.width = 12, .height = 3, .data = testing::raw_image(12, 3, 0)}}};
  EXPECT_EQ(code_of_message(strip), ErrorCode::InvalidField);  // 12x3 is not 6 faces of 3
  EXPECT_EQ(code_of_message(RenderedFrame{.width = 2, .height = 2, .inline_data = {1, 2, 3, 4}}),
            ErrorCode::InvalidField);
}

TEST(HostileMessage, UvBuffersWhoseRangesLie) {
  const UvBufferReply good = testing::first_sample<UvBufferReply>();
  UvBufferReply uv = good;
  uv.faces[4].first_index = 2;
  EXPECT_EQ(code_of_message(uv), ErrorCode::InvalidField);
  uv = good;
  uv.vertices[0].face = 4;  // in face 0's range
  EXPECT_EQ(code_of_message(uv), ErrorCode::InvalidField);
  uv = good;
  uv.uv_kind = UvKind::Affine;  // then uvq must be zero
  EXPECT_EQ(code_of_message(uv), ErrorCode::InvalidField);
  uv = good;
  uv.counters.triangles_out = 3;
  EXPECT_EQ(code_of_message(uv), ErrorCode::InvalidField);
  std::vector<uint8_t> bytes = encode(good, 1);
  put_u32(bytes, body_at(24), 1);  // atlas_width
  EXPECT_EQ(code_of(bytes), ErrorCode::InvalidField);
}

TEST(HostileMessage, HandshakeFieldsThatContradictThemselves) {
  EXPECT_EQ(code_of_message(Hello{.min_version = 2, .max_version = 1}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(Hello{.min_version = 0, .max_version = 1}), ErrorCode::InvalidField);
  EXPECT_EQ(code_of_message(Hello{.client_name = "bad \xC0\xAF utf-8"}), ErrorCode::InvalidField);
  HelloReply reply = testing::first_sample<HelloReply>();
  reply.capabilities.modes.push_back(RenderMode::Atlas);
  EXPECT_EQ(code_of_message(reply), ErrorCode::InvalidField);
  reply = testing::first_sample<HelloReply>();
  reply.capabilities.active_backend = Backend::EglGbm;
  EXPECT_EQ(code_of_message(reply), ErrorCode::InvalidField);
  reply = testing::first_sample<HelloReply>();
  reply.limits.max_frame_bytes = 100;
  EXPECT_EQ(code_of_message(reply), ErrorCode::InvalidField);
  reply = testing::first_sample<HelloReply>();
  reply.version = kMaxProtocolVersion + 1;
  EXPECT_EQ(code_of_message(reply), ErrorCode::InvalidField);
  reply.version = 0;
  EXPECT_EQ(code_of_message(reply), ErrorCode::InvalidField);
}

TEST(HostileMessage, InlineRawFrameThatCouldNotComeBack) {
  Limits small;
  small.max_frame_bytes = 1 << 20;
  EXPECT_EQ(code_of_message(Render{.width = 1024, .height = 1024}, small), ErrorCode::LimitExceeded);
  EXPECT_TRUE(decode_encoded(Render{.width = 1024, .height = 1024, .delivery = Delivery::Memfd}, small).ok());
  EXPECT_TRUE(decode_encoded(Render{.width = 1024, .height = 1024, .format = ImageFormat::Png}, small).ok());
  // The pixels are padded to 8 (SPEC.md §5.6): 999 texels are 3996 bytes, 4000 with their padding.
  Limits odd;
  odd.max_frame_bytes = 4100;
  EXPECT_TRUE(decode_encoded(Render{.width = 998, .height = 1}, odd).ok());  // 24 + 80 + 3992 = 4096
  EXPECT_EQ(code_of_message(Render{.width = 999, .height = 1}, odd), ErrorCode::LimitExceeded);  // 4104
}

TEST(HostileMessage, WrongDirection) {
  DecodeResult<Request> request = decode_request(frame_of(encode(Pong{}, 1)));
  ASSERT_FALSE(request.ok());
  EXPECT_EQ(request.error().code, ErrorCode::WrongDirection);
  DecodeResult<Reply> reply = decode_reply(frame_of(encode(Ping{}, 1)));
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.error().code, ErrorCode::WrongDirection);
}

}  // namespace
}  // namespace envmap::protocol

namespace envmap::protocol {
namespace {

TEST(HostileMessage, ValidateRefusesValuesNoDecoderCouldProduce) {
  // A sender's struct with an out-of-range enum, checked before it is sent.
  EXPECT_TRUE(validate(Render{.mode = static_cast<RenderMode>(99)}).has_value());
  HelloReply reply = testing::first_sample<HelloReply>();
  reply.capabilities.modes.push_back(static_cast<RenderMode>(200));  // must not shift past 64 bits
  ASSERT_TRUE(validate(reply).has_value());
  EXPECT_EQ(validate(reply)->code, ErrorCode::InvalidField);
  EXPECT_TRUE(validate(GetUvs{.atlas_layout = static_cast<AtlasLayout>(3)}).has_value());
  EXPECT_TRUE(validate(UploadEnvironment{.layout = static_cast<EnvironmentLayout>(4)}).has_value());
}

}  // namespace
}  // namespace envmap::protocol
