// Prints "name hex" lines: requests encoded by the C++ protocol library, which the Python client's
// tests (client/python/tests/test_codec.py) compare with its own encoder, message by message. With
// --message-table: "name value first_version" for every row of protocol/message_table.h, which the
// same tests compare with the Python client's MessageType.
#include <cstdio>
#include <string_view>
#include <vector>

#include "protocol/codec.h"

namespace p = envmap::protocol;

namespace {

void dump(const char* name, const std::vector<uint8_t>& bytes) {
  std::printf("%s ", name);
  for (uint8_t b : bytes) std::printf("%02x", b);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string_view(argv[1]) == "--message-table") {
#define ENVMAP_DUMP_ROW(Enumerator, value, wire, Struct, since) std::printf("%s %u %u\n", #wire, value, since);
    ENVMAP_PROTOCOL_MESSAGES(ENVMAP_DUMP_ROW)
#undef ENVMAP_DUMP_ROW
    return 0;
  }
  dump("hello", p::encode(p::Hello{.client_name = "python"}, 7));
  dump("render", p::encode(p::Render{.eye = {0.5f, 1.25f, 3.0f},
                                     .width = 64,
                                     .height = 48,
                                     .mode = p::RenderMode::Atlas,
                                     .box_projection = true,
                                     .format = p::ImageFormat::Png,
                                     .delivery = p::Delivery::Memfd},
                           8));
  dump("get_uvs", p::encode(p::GetUvs{.eye = {0.6f, 1.2f, 3.2f},
                                      .cull_backfaces = false,
                                      .object_transform = p::Mat4f::translation({0.25f, -0.5f, 1.0f}),
                                      .uv_kind = p::UvKind::Projective,
                                      .atlas_layout = p::AtlasLayout::HorizontalCross,
                                      .face_size = 64,
                                      .gutter = 3},
                            9));
  dump("render_v3",
       p::encode(p::Render{.width = 32,
                           .height = 16,
                           .mode = p::RenderMode::Raytrace,
                           .quality = p::RenderQuality{.flags = p::kQualityExactPose | p::kQualityDirectionErrorSet,
                                                       .max_direction_error = 0.25f,
                                                       .texture_filter = p::TextureFilter::Bilinear,
                                                       .reference_samples = 4}},
                 22));
  dump("get_uvs_v3",
       p::encode(p::GetUvs{.face_size = 128,
                           .quality = p::UvQuality{.flags = p::kQualityDirectionErrorSet, .max_direction_error = 0.5f}},
                 23));
  dump("select_scene", p::encode(p::SelectScene{.object = p::TorusParams{1.5f, 0.5f, 24, 12},
                                                .object_transform = p::Mat4f::translation({0.0f, 0.5f, 0.0f}),
                                                .room = p::RoomKind::BuiltinRoom,
                                                .room_half_size = 5.0f},
                                 10));
  dump("upload_mesh", p::encode(p::UploadMesh{.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
                                              .normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}},
                                              .indices = {0, 1, 2}},
                                11));
  std::vector<uint8_t> texels(24);
  for (size_t i = 0; i < texels.size(); ++i) texels[i] = static_cast<uint8_t>(i);
  dump(
      "upload_environment",
      p::encode(p::UploadEnvironment{.layout = p::EnvironmentLayout::Strip6x1,
                                     .images = {p::EnvironmentImage{
                                         .format = p::ImageFormat::RawRgba8, .width = 6, .height = 1, .data = texels}}},
                12));
  const std::string radiance = "#?RADIANCE\n";
  dump("upload_environment_v2",
       p::encode(p::UploadEnvironment{.layout = p::EnvironmentLayout::Strip6x1,
                                      .images = {p::EnvironmentImage{.format = p::ImageFormat::RadianceHdr,
                                                                     .width = 6,
                                                                     .height = 1,
                                                                     .data = {radiance.begin(), radiance.end()}}},
                                      .exposure_stops = -1.5f},
                 21));
  dump("get_stats", p::encode(p::GetStats{}, 13));
  dump("ping", p::encode(p::Ping{.payload = 0x0123456789ABCDEFull}, 14));
  dump("release_mesh", p::encode(p::ReleaseMesh{.mesh = {2, 3}}, 15));
  dump("release_frame", p::encode(p::ReleaseFrame{.sequence = 0x0102030405060708ull}, 16));
  dump("get_resources", p::encode(p::GetResources{}, 17));
  dump("keep_mesh", p::encode(p::KeepMesh{.mesh = {4, 5}}, 18));
  dump("get_atlas", p::encode(p::GetAtlas{.format = p::ImageFormat::RawRgba8, .delivery = p::Delivery::Memfd}, 19));
  dump("get_atlas_level",
       p::encode(p::GetAtlas{.format = p::ImageFormat::Png, .delivery = p::Delivery::Inline, .level = 2}, 21));
  dump("subscribe", p::encode(p::Subscribe{.events = p::kAllEvents}, 20));
  return 0;
}
