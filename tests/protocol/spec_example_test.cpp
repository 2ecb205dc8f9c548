// The worked examples of protocol/SPEC.md §9 are exactly what the encoder produces, so the document
// cannot drift from the code. Each example is a fenced block after an <!-- example: NAME --> marker;
// a line is "OFFSET  HEX BYTES ...  # comment".
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

std::filesystem::path spec_path() { return std::filesystem::path(ENVMAP_SOURCE_DIR) / "protocol" / "SPEC.md"; }

bool is_hex_byte(const std::string& token) {
  return token.size() == 2 && std::isxdigit(static_cast<unsigned char>(token[0])) &&
         std::isxdigit(static_cast<unsigned char>(token[1]));
}

// Every example block of the spec, by name. Offsets are checked against the bytes before them.
std::map<std::string, std::vector<uint8_t>> read_examples() {
  std::ifstream in(spec_path());
  EXPECT_TRUE(in.good()) << spec_path();
  std::map<std::string, std::vector<uint8_t>> examples;
  const std::string marker = "<!-- example: ";
  std::string line, name;
  bool in_block = false;
  while (std::getline(in, line)) {
    if (line.rfind(marker, 0) == 0) {
      name = line.substr(marker.size(), line.find(" -->") - marker.size());
      continue;
    }
    if (!name.empty() && line.rfind("```", 0) == 0) {
      in_block = !in_block;
      if (!in_block) name.clear();
      continue;
    }
    if (!in_block) continue;
    std::vector<uint8_t>& bytes = examples[name];
    std::istringstream words(line.substr(0, line.find('#')));
    std::string offset;
    words >> offset;
    EXPECT_EQ(std::stoul(offset, nullptr, 16), bytes.size()) << name << ": " << line;
    for (std::string token; words >> token;) {
      EXPECT_TRUE(is_hex_byte(token)) << name << ": " << line;
      bytes.push_back(static_cast<uint8_t>(std::stoul(token, nullptr, 16)));
    }
  }
  return examples;
}

std::string hex_dump(const std::vector<uint8_t>& bytes) {
  std::ostringstream out;
  for (size_t i = 0; i < bytes.size(); ++i) {
    static constexpr char kHex[] = "0123456789abcdef";
    out << kHex[bytes[i] >> 4] << kHex[bytes[i] & 0xF] << ((i % 16 == 15) ? '\n' : ' ');
  }
  return out.str();
}

// The messages of SPEC.md §9, as a client and the daemon would build them.
std::map<std::string, std::pair<Message, uint64_t>> spec_messages() {
  HelloReply reply;
  reply.version = 1;
  reply.capabilities.modes = {RenderMode::Atlas,        RenderMode::AtlasProj, RenderMode::CubemapVertex,
                              RenderMode::CubemapPixel, RenderMode::Spheremap, RenderMode::Raytrace};
  reply.capabilities.formats = {ImageFormat::RawRgba8, ImageFormat::Png};
  reply.capabilities.deliveries = {Delivery::Inline, Delivery::Memfd};
  reply.capabilities.backends = {Backend::EglSurfaceless, Backend::OsMesa};
  reply.capabilities.active_backend = Backend::EglSurfaceless;
  reply.server_description = "envmapd 0.1.0";
  HelloReply reply_v2;  // §9.1's second hello_reply: egl-gbm asked for, egl-surfaceless after a fallback
  reply_v2.version = 2;
  reply_v2.capabilities.modes = {RenderMode::AtlasProj};
  reply_v2.capabilities.formats = {ImageFormat::RawRgba8};
  reply_v2.capabilities.deliveries = {Delivery::Inline};
  reply_v2.capabilities.backends = {Backend::EglSurfaceless, Backend::OsMesa};
  reply_v2.capabilities.active_backend = Backend::EglSurfaceless;
  reply_v2.capabilities.requested_backend = BackendRequest::EglGbm;
  reply_v2.capabilities.backend_fallback_reason = "egl-gbm: no DRM render node under /dev/dri (not on this machine)";
  reply_v2.server_description = "envmapd 0.2.0";
  // §9.2's render and frame, which §9.6 and §9.4 send again on later versions' connections.
  const Render render{.eye = {0, 0, 3},
                      .target = {0, 0, 0},
                      .up = {0, 1, 0},
                      .vertical_fov_deg = 45,
                      .width = 2,
                      .height = 1,
                      .mode = RenderMode::AtlasProj};
  Render render_v3 = render;  // §9.6: "the render of §9.2" on a version 3 connection, with its quality
  render_v3.quality = RenderQuality{
      .flags = kQualityDirectionErrorSet, .max_direction_error = 0.25f, .texture_filter = TextureFilter::Trilinear};
  const RenderedFrame frame{.width = 2,
                            .height = 1,
                            .mode = RenderMode::AtlasProj,
                            .sequence = 1,
                            .timing = {.queue_ns = 1500, .uv_ns = 20000, .render_ns = 350000, .readback_ns = 12000},
                            .inline_data = {0xff, 0x00, 0x00, 0xff, 0x00, 0x80, 0xff, 0xff}};
  RenderedFrame frame_v2 = frame;  // §9.4: "the same frame as §9.2" on a version 2 connection
  frame_v2.environment_generation = 7;
  return {
      {"hello", {Hello{.min_version = 1, .max_version = 1, .client_name = "envmapctl"}, 1}},
      {"hello_reply", {reply, 1}},
      {"hello_reply_v2", {reply_v2, 1}},
      {"render", {render, 2}},
      {"frame", {frame, 2}},
      {"get_resources", {GetResources{}, 3}},
      {"resources",
       {ResourcesReply{.memory_budget = 1ull << 30,
                       .memory_used = 12u << 20,
                       .memory_peak = 16u << 20,
                       .meshes_bytes = 1u << 20,
                       .scene_bytes = 6u << 20,
                       .input_bytes = 0,
                       .output_bytes = 3u << 20,
                       .memfd_bytes = 1u << 20,
                       .work_bytes = 1u << 20,
                       .over_budget_refusals = 2,
                       .jobs_cancelled = 1,
                       .clients_connected = 3,
                       .max_clients = 64,
                       .peer_connections = 2,
                       .max_connections_per_peer = 16,
                       .connection_meshes = 1,
                       .max_meshes_per_peer = 64,
                       .memfd_frames_in_flight = 1,
                       .max_memfd_frames = 4,
                       .hello_timeout_ms = 5000,
                       .idle_timeout_ms = 0},
        3}},
      {"subscribe",
       {Subscribe{.events = event_bit(EventKind::EnvironmentChanged) | event_bit(EventKind::SceneChanged)}, 4}},
      {"event", {Event{.kind = EventKind::EnvironmentChanged, .faces = 0x01, .generation = 7}, 0}},
      {"get_atlas", {GetAtlas{.format = ImageFormat::RawRgba8, .delivery = Delivery::Inline}, 5}},
      {"atlas",
       {testing::delivered_by_memfd(AtlasReply{.atlas_layout = AtlasLayout::Strip6x1,
                                               .face_size = 1,
                                               .gutter = 1,
                                               .format = ImageFormat::Png,
                                               .environment_generation = 7,
                                               .sequence = kAtlasSequenceBase + 1,
                                               .encode_ns = 90000},
                                    1234),
        5}},
      {"render_v3", {render_v3, 6}},
      {"get_uvs",
       {GetUvs{.eye = {0.0f, 0.0f, 3.0f},
               .cull_backfaces = true,
               .uv_kind = UvKind::Projective,
               .atlas_layout = AtlasLayout::Grid3x2,
               .face_size = 64,
               .gutter = 2},
        7}},
      {"upload_mesh",
       {UploadMesh{.positions = {{0.0f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}},
                   .normals = {{0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 1.0f}},
                   .indices = {0, 1, 2}},
        8}},
      {"frame_v2", {frame_v2, 2}},
  };
}

// The examples whose layout is version 2's (SPEC.md §5.7: the frame with its environment generation)
// or version 3's (§5.6: the render with its quality). hello_reply_v2 decodes by its own version
// field whatever is passed; 2 says which it is.
uint32_t example_version(const std::string& name) {
  if (name == "render_v3") return 3;
  return name == "frame_v2" || name == "hello_reply_v2" ? 2 : 1;
}

TEST(SpecExamples, EveryExampleIsTheEncodersOutput) {
  const auto examples = read_examples();
  const auto messages = spec_messages();
  ASSERT_EQ(examples.size(), messages.size());
  for (const auto& [name, message_and_id] : messages) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(examples.count(name)) << "SPEC.md has no example " << name;
    const std::vector<uint8_t> encoded = encode(message_and_id.first, message_and_id.second);
    EXPECT_EQ(examples.at(name), encoded) << "the encoder now writes:\n" << hex_dump(encoded);
  }
}

TEST(SpecExamples, EveryExampleDecodesToItsMessage) {
  const auto messages = spec_messages();
  for (const auto& [name, bytes] : read_examples()) {
    SCOPED_TRACE(name);
    DecodeResult<Message> decoded = decode_message(testing::frame_of(bytes), Limits{}, example_version(name));
    ASSERT_TRUE(decoded.ok()) << decoded.error().detail;
    EXPECT_EQ(decoded.value(), messages.at(name).first);
  }
}

TEST(SpecExamples, MemfdVariantIsAsDescribed) {
  // SPEC.md §9.2's last paragraph: flags 1, delivery 1, body_length 80, no pixels.
  const RenderedFrame inline_frame = std::get<RenderedFrame>(spec_messages().at("frame").first);
  const RenderedFrame frame = testing::delivered_by_memfd(inline_frame, inline_frame.inline_data.size());
  const Frame framed = testing::frame_of(encode(frame, 2));
  EXPECT_EQ(framed.header.flags, kFlagFdAttached);
  EXPECT_EQ(framed.header.body_length, 80u);
  EXPECT_EQ(framed.body[16], 1);
}

}  // namespace
}  // namespace envmap::protocol
