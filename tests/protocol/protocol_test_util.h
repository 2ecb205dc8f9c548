// Helpers of the protocol suites: one sample of every message, framing a byte string, and patching
// fields of encoded frames to build hostile ones.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/codec.h"

namespace envmap::protocol::testing {

// Splits bytes into frames with a fresh reader; fails the test on a framing error or leftovers.
inline std::vector<Frame> frames_of(std::span<const uint8_t> bytes, const Limits& limits = Limits{}) {
  FrameReader reader(limits);
  reader.feed(bytes);
  std::vector<Frame> frames;
  for (;;) {
    ReadStep step = reader.next();
    if (Frame* frame = std::get_if<Frame>(&step)) {
      frames.push_back(std::move(*frame));
    } else {
      if (const FramingError* error = std::get_if<FramingError>(&step)) ADD_FAILURE() << error->detail;
      break;
    }
  }
  EXPECT_FALSE(reader.mid_frame());
  return frames;
}

inline Frame frame_of(std::span<const uint8_t> bytes, const Limits& limits = Limits{}) {
  std::vector<Frame> frames = frames_of(bytes, limits);
  if (frames.size() != 1) {
    ADD_FAILURE() << frames.size() << " frames, expected 1";
    return {};
  }
  return std::move(frames[0]);
}

// Encodes, frames and decodes; the decoder's verdict on `message` as sent.
template <class T>
DecodeResult<Message> decode_encoded(const T& message, const Limits& limits = Limits{}, uint64_t request_id = 1) {
  return decode_message(frame_of(encode(message, request_id)), limits);
}

inline void put_u32(std::vector<uint8_t>& bytes, size_t offset, uint32_t value) {
  for (size_t i = 0; i < 4; ++i) bytes.at(offset + i) = static_cast<uint8_t>(value >> (8 * i));
}
inline void put_u64(std::vector<uint8_t>& bytes, size_t offset, uint64_t value) {
  for (size_t i = 0; i < 8; ++i) bytes.at(offset + i) = static_cast<uint8_t>(value >> (8 * i));
}
inline void put_f32(std::vector<uint8_t>& bytes, size_t offset, float value) {
  uint32_t bits = 0;
  std::memcpy(&bits, &value, 4);
  put_u32(bytes, offset, bits);
}
// Offset of body byte `body_offset` in an encoded frame.
inline size_t body_at(size_t body_offset) { return kHeaderSize + body_offset; }

// A PNG prefix the decoder accepts for its dimensions (signature, IHDR, IEND; not a decodable image:
// the library only reads the header, the daemon decodes).
inline std::vector<uint8_t> fake_png(uint32_t width, uint32_t height) {
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  for (uint32_t v : {width, height})
    for (int shift = 24; shift >= 0; shift -= 8) png.push_back(static_cast<uint8_t>(v >> shift));
  for (uint8_t b : std::initializer_list<uint8_t>{8, 6, 0, 0, 0}) png.push_back(b);  // RGBA8, no interlace
  for (int i = 0; i < 4; ++i) png.push_back(0);                                      // CRC (unchecked here)
  for (uint8_t b : std::initializer_list<uint8_t>{0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82})
    png.push_back(b);
  return png;
}

inline std::vector<uint8_t> raw_image(uint32_t width, uint32_t height, uint8_t seed) {
  std::vector<uint8_t> data(size_t{width} * height * 4);
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(seed + i * 7);
  return data;
}

// `reply` (a frame or an atlas) as the daemon sends it through a memfd: delivery memfd, the image's
// `memfd_size` bytes in the attached file, none inline. The samples and the spec examples have memfd
// variants of both replies; this is the one way they are made.
template <class T>
T delivered_by_memfd(T reply, uint64_t memfd_size) {
  reply.delivery = Delivery::Memfd;
  reply.memfd_size = memfd_size;
  reply.inline_data.clear();
  return reply;
}

// One valid instance of every message, with values away from the defaults where it matters.
inline std::vector<Message> sample_messages() {
  std::vector<Message> all;
  all.push_back(Hello{.min_version = 1, .max_version = 1, .client_name = "envmapctl 0.1 — tests"});
  all.push_back(SelectScene{.object = UvSphereParams{.rings = 16, .segments = 32, .radius = 0.75f},
                            .object_transform = Mat4f::translation({0.5f, -1.0f, 2.0f})});
  all.push_back(SelectScene{
      .object = IcosphereParams{.level = 4, .radius = 2.0f}, .room = RoomKind::None, .room_half_size = 0.0f});
  all.push_back(SelectScene{.object = TorusParams{}, .room_half_size = 10.0f});
  all.push_back(SelectScene{.object = SmoothCubeParams{.subdivisions = 3, .half_size = 0.5f}});
  all.push_back(SelectScene{.object = MeshId{.index = 7, .generation = 3}});
  all.push_back(UploadMesh{.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                           .normals = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, -1, -1}},
                           .indices = {0, 1, 2, 0, 2, 3, 1, 3, 2}});
  all.push_back(ReleaseMesh{.mesh = {.index = 2, .generation = 9}});
  {
    UploadEnvironment faces{.layout = EnvironmentLayout::SixFaces};
    for (uint8_t f = 0; f < 6; ++f)
      faces.images.push_back({.format = ImageFormat::RawRgba8, .width = 3, .height = 3, .data = raw_image(3, 3, f)});
    faces.images[4] = {.format = ImageFormat::Png, .width = 3, .height = 3, .data = fake_png(3, 3)};
    all.push_back(std::move(faces));
  }
  all.push_back(UploadEnvironment{
      .layout = EnvironmentLayout::HorizontalCross,
      .images = {{.format = ImageFormat::RawRgba8, .width = 8, .height = 6, .data = raw_image(8, 6, 1)}}});
  all.push_back(Render{.eye = {1, 2, 3},
                       .target = {0, 0.5f, 0},
                       .up = {0, 0, 1},
                       .vertical_fov_deg = 60,
                       .width = 33,
                       .height = 17,
                       .mode = RenderMode::CubemapPixel,
                       .box_projection = true,
                       .format = ImageFormat::Png,
                       .delivery = Delivery::Memfd});
  all.push_back(GetUvs{.eye = {0, 1, 4},
                       .cull_backfaces = false,
                       .object_transform = Mat4f::translation({1, 1, 1}),
                       .uv_kind = UvKind::Projective,
                       .atlas_layout = AtlasLayout::HorizontalCross,
                       .face_size = 128,
                       .gutter = 4});
  all.push_back(GetStats{});
  all.push_back(Ping{.payload = 0x0123456789ABCDEFull});
  all.push_back(ReleaseFrame{.sequence = 0x8000000000000001ull});
  all.push_back(GetResources{});
  all.push_back(KeepMesh{.mesh = {.index = 5, .generation = 2}});
  all.push_back(GetAtlas{.format = ImageFormat::RawRgba8, .delivery = Delivery::Memfd});
  all.push_back(GetAtlas{.level = 3});
  all.push_back(Subscribe{.events = event_bit(EventKind::EnvironmentChanged) | event_bit(EventKind::ShuttingDown)});
  all.push_back(Ack{});
  all.push_back(HelloReply{.version = 1,
                           .capabilities = {.modes = {RenderMode::Atlas, RenderMode::AtlasProj, RenderMode::Raytrace},
                                            .formats = {ImageFormat::RawRgba8, ImageFormat::Png},
                                            .deliveries = {Delivery::Inline, Delivery::Memfd},
                                            .backends = {Backend::EglSurfaceless, Backend::OsMesa},
                                            .active_backend = Backend::OsMesa},
                           .limits = Limits{}.lowered_to(Limits{.max_image_dimension = 2048}),
                           .server_description = "envmapd 0.1.0, osmesa"});
  all.push_back(MeshUploaded{.mesh = {.index = 0, .generation = 1}});
  all.push_back(RenderedFrame{.width = 2,
                              .height = 3,
                              .mode = RenderMode::Atlas,
                              .sequence = 42,
                              .timing = {.queue_ns = 1, .uv_ns = 2, .render_ns = 3, .readback_ns = 4, .encode_ns = 5},
                              .inline_data = raw_image(2, 3, 9)});
  all.push_back(delivered_by_memfd(
      RenderedFrame{.width = 640, .height = 480, .format = ImageFormat::Png, .sequence = 43}, 12345));
  {
    UvBufferReply uv{.uv_kind = UvKind::Both, .atlas_layout = AtlasLayout::Strip6x1, .face_size = 64, .gutter = 1};
    for (uint32_t face : {0u, 0u, 0u, 4u, 4u, 4u}) {
      const float f = static_cast<float>(uv.vertices.size());
      uv.vertices.push_back(
          {.position = {f, 1, 2}, .normal = {0, 1, 0}, .uv = {0.25f, f / 8}, .uvq = {0.5f, 0.25f, 2.0f}, .face = face});
    }
    uv.indices = {0, 1, 2, 3, 4, 5};
    uv.faces[0] = {0, 3};
    for (size_t f = 1; f < 6; ++f) uv.faces[f] = {3, f == 4 ? 3u : 0u};
    uv.faces[5] = {6, 0};
    uv.counters = {
        .triangles_in = 4, .culled = 1, .clipped = 1, .subdivided = 0, .triangles_out = 2, .generate_ns = 77};
    all.push_back(std::move(uv));
  }
  all.push_back(StatsReply{.uptime_ns = 1,
                           .clients_connected = 2,
                           .clients_total = 3,
                           .requests_total = 4,
                           .message_errors = 5,
                           .framing_errors = 6,
                           .frames_rendered = 7,
                           .frames_superseded = 8,
                           .uv_buffers_generated = 9,
                           .uv_cache_hits = 10,
                           .meshes_live = 11,
                           .bytes_received = 12,
                           .bytes_sent = 13});
  all.push_back(Pong{.payload = 99});
  all.push_back(ResourcesReply{.memory_budget = 1ull << 32,
                               .memory_used = 3000000,
                               .memory_peak = 4000000,
                               .meshes_bytes = 1000,
                               .scene_bytes = 2000,
                               .input_bytes = 3000,
                               .output_bytes = 4000,
                               .memfd_bytes = 5000,
                               .work_bytes = 6000,
                               .over_budget_refusals = 7,
                               .jobs_cancelled = 8,
                               .clients_connected = 9,
                               .max_clients = 64,
                               .peer_connections = 2,
                               .max_connections_per_peer = 16,
                               .connection_meshes = 3,
                               .max_meshes_per_peer = 32,
                               .memfd_frames_in_flight = 1,
                               .max_memfd_frames = 4,
                               .hello_timeout_ms = 5000,
                               .idle_timeout_ms = 0xFFFFFFFFu});
  all.push_back(AtlasReply{.atlas_layout = AtlasLayout::Strip6x1,
                           .face_size = 2,
                           .gutter = 1,
                           .format = ImageFormat::RawRgba8,
                           .environment_generation = 7,
                           .encode_ns = 11,
                           .inline_data = raw_image(24, 4, 3)});
  all.push_back(delivered_by_memfd(AtlasReply{.face_size = 512,
                                              .gutter = 2,
                                              .format = ImageFormat::Png,
                                              .environment_generation = 1,
                                              .sequence = kAtlasSequenceBase + 1},
                                   9999));
  all.push_back(delivered_by_memfd(AtlasReply{.face_size = 512,
                                              .gutter = 4,
                                              .level = 2,
                                              .format = ImageFormat::RawRgba8,
                                              .environment_generation = 3,
                                              .sequence = kAtlasSequenceBase + 2},
                                   390u * 260u * 4u));
  all.push_back(Event{.kind = EventKind::EnvironmentChanged, .faces = 0x05, .generation = 12});
  all.push_back(Event{.kind = EventKind::ShuttingDown});
  all.push_back(ErrorReply{.code = ErrorCode::StaleMeshId, .failed_type = 0x0002, .message = "mesh 7/3 was released"});
  return all;
}

// The request id a sample travels with: an event is pushed with 0, everything else with `id`.
inline uint64_t request_id_for(const Message& m, uint64_t id) { return std::holds_alternative<Event>(m) ? 0 : id; }

// The messages whose layout differs in version 2 (frame and uv_buffer carry the environment
// generation), as version 2 sends them: they decode only with version 2.
inline std::vector<Message> sample_messages_v2_layouts() {
  std::vector<Message> all;
  for (const Message& m : sample_messages()) {
    if (const auto* f = std::get_if<RenderedFrame>(&m)) {
      RenderedFrame v2 = *f;
      v2.environment_generation = 0x1122334455667788ull;
      all.push_back(std::move(v2));
    } else if (const auto* uv = std::get_if<UvBufferReply>(&m)) {
      UvBufferReply v2 = *uv;
      v2.environment_generation = 3;
      all.push_back(std::move(v2));
    } else if (const auto* env = std::get_if<UploadEnvironment>(&m)) {
      UploadEnvironment v2 = *env;
      v2.exposure_stops = 1.5f;
      all.push_back(std::move(v2));
    }
  }
  // The HDR formats exist only in the version 2 layout (the daemon reads the sizes from the files).
  const std::string radiance = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 12\n";
  all.push_back(
      UploadEnvironment{.layout = EnvironmentLayout::Strip6x1,
                        .images = {EnvironmentImage{.format = ImageFormat::RadianceHdr,
                                                    .width = 12,
                                                    .height = 2,
                                                    .data = std::vector<uint8_t>(radiance.begin(), radiance.end())}},
                        .exposure_stops = -2.0f});
  all.push_back(UploadEnvironment{
      .layout = EnvironmentLayout::Grid3x2,
      .images = {EnvironmentImage{
          .format = ImageFormat::OpenExr, .width = 3, .height = 2, .data = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, 9}}},
      .exposure_stops = 0.0f});
  return all;
}

// The first sample of message type T.
template <class T>
T first_sample() {
  for (const Message& m : sample_messages())
    if (const T* found = std::get_if<T>(&m)) return *found;
  ADD_FAILURE() << "no sample";
  return T{};
}

inline std::string type_name_of(const Message& m) {
  return std::visit(
      [](const auto& v) { return std::string(message_type_name(message_type_of<std::decay_t<decltype(v)>>())); }, m);
}

}  // namespace envmap::protocol::testing
