// envmapctl upload-faces, upload-env, upload-mesh: give the daemon an environment or a mirror mesh.
#include <map>

#include "cli.h"
#include "envmapd/png_info.h"
#include "file_io.h"
#include "geometry/obj_loader.h"
#include "io/hdr_image.h"

namespace envmapctl {
namespace p = envmap::protocol;

namespace {

// Image files go to the daemon as they are (it decodes them, and tone-maps HDR files); only their
// format (by signature) and declared size are read here, for the image descriptors.
std::optional<p::EnvironmentImage> file_image(const std::string& path, std::string& why) {
  std::optional<std::vector<uint8_t>> bytes = read_file(path, why);
  if (!bytes) return std::nullopt;
  if (std::optional<envmapd::PngSize> size = envmapd::png_size(*bytes))
    return p::EnvironmentImage{
        .format = p::ImageFormat::Png, .width = size->width, .height = size->height, .data = std::move(*bytes)};
  const bool radiance = envmap::io::is_radiance_hdr(bytes->data(), bytes->size());
  if (!radiance && !envmap::io::is_openexr(bytes->data(), bytes->size())) {
    why = path + " is not a PNG, Radiance HDR or OpenEXR file";
    return std::nullopt;
  }
  envmap::Result<envmap::io::ImageSize> size = radiance ? envmap::io::radiance_size(bytes->data(), bytes->size(), path)
                                                        : envmap::io::openexr_size(bytes->data(), bytes->size(), path);
  if (!size) {
    why = size.error().message;
    return std::nullopt;
  }
  return p::EnvironmentImage{.format = radiance ? p::ImageFormat::RadianceHdr : p::ImageFormat::OpenExr,
                             .width = static_cast<uint32_t>(size->width),
                             .height = static_cast<uint32_t>(size->height),
                             .data = std::move(*bytes)};
}

int upload_environment(const GlobalOptions& options, p::EnvironmentLayout layout, const std::vector<std::string>& files,
                       std::optional<float> exposure) {
  p::UploadEnvironment request{.layout = layout, .images = {}, .exposure_stops = exposure};
  for (const std::string& file : files) {
    std::string why;
    std::optional<p::EnvironmentImage> image = file_image(file, why);
    if (!image) return report_usage(why);
    request.images.push_back(std::move(*image));
  }
  int exit_code = kExitOk;
  std::optional<envmapd::Client> client = open_session(options, exit_code);
  if (!client) return exit_code;
  if (envmapd::Expected<envmapd::Done> done = client->upload_environment(request); !done) return report(done.error());
  return kExitOk;
}

struct MeshArgs {
  std::string file;
  bool select = false;
  float room_half_size = 5.0f;
};

int upload_mesh(const GlobalOptions& options, const MeshArgs& args) {
  envmap::Result<envmap::Mesh> mesh = envmap::load_obj(args.file);
  if (!mesh) return report_usage(mesh.error().message);
  p::UploadMesh request;
  for (const auto& v : mesh->positions) request.positions.push_back({v.x, v.y, v.z});
  for (const auto& n : mesh->normals) request.normals.push_back({n.x, n.y, n.z});
  request.indices = mesh->indices;
  int exit_code = kExitOk;
  std::optional<envmapd::Client> client = open_session(options, exit_code);
  if (!client) return exit_code;
  envmapd::Expected<p::MeshId> id = client->upload_mesh(request);
  if (!id) return report(id.error());
  if (args.select) {
    const p::SelectScene scene{.object = id.value(),
                               .object_transform = {},
                               .room = p::RoomKind::BuiltinRoom,
                               .room_half_size = args.room_half_size};
    if (envmapd::Expected<envmapd::Done> done = client->select_scene(scene); !done) return report(done.error());
  }
  // The id, for a later select or release: "INDEX GENERATION".
  std::printf("%u %u\n", id->index, id->generation);
  return kExitOk;
}

}  // namespace

void add_upload_commands(CLI::App& app, Action& action) {
  // The exposure of HDR files, in stops (SPEC.md §5.5: added to the daemon's --env-exposure); sent
  // only when given, and then it needs protocol version 2, as HDR files do.
  auto exposure = std::make_shared<std::optional<float>>();
  auto add_exposure = [exposure](CLI::App* sub) {
    sub->add_option(
           "--exposure", *exposure,
           "HDR files: stops added to the daemon's --env-exposure (linear values times 2^stops before tone mapping)")
        ->check(CLI::Range(p::kMinExposureStops, p::kMaxExposureStops));
  };
  auto faces = std::make_shared<std::vector<std::string>>();
  CLI::App* f = app.add_subcommand("upload-faces", "upload six cube faces (PNG, .hdr or .exr) as the environment");
  f->add_option("faces", *faces,
                "six square PNG, Radiance .hdr or OpenEXR .exr files of one size, in the order +X -X +Y -Y +Z -Z")
      ->expected(6)
      ->required()
      ->check(CLI::ExistingFile);
  add_exposure(f);
  f->callback([faces, exposure, &action] {
    action = [faces, exposure](const GlobalOptions& o) {
      return upload_environment(o, p::EnvironmentLayout::SixFaces, *faces, *exposure);
    };
  });

  auto env = std::make_shared<std::pair<std::string, std::string>>("", "3x2");
  const std::map<std::string, p::EnvironmentLayout> layouts = {{"3x2", p::EnvironmentLayout::Grid3x2},
                                                               {"6x1", p::EnvironmentLayout::Strip6x1},
                                                               {"cross", p::EnvironmentLayout::HorizontalCross}};
  CLI::App* e =
      app.add_subcommand("upload-env", "upload one image (PNG, .hdr or .exr) holding all six faces as the environment");
  e->add_option("image", env->first, "PNG, Radiance .hdr or OpenEXR .exr file: faces edge to edge, no gutters")
      ->required()
      ->check(CLI::ExistingFile);
  e->add_option("--layout", env->second, "3x2 (+X -X +Y / -Y +Z -Z), 6x1, or cross (4x3)")
      ->check(CLI::IsMember({"3x2", "6x1", "cross"}))
      ->capture_default_str();
  add_exposure(e);
  e->callback([env, layouts, exposure, &action] {
    action = [env, layouts, exposure](const GlobalOptions& o) {
      return upload_environment(o, layouts.at(env->second), {env->first}, *exposure);
    };
  });

  auto mesh = std::make_shared<MeshArgs>();
  CLI::App* m = app.add_subcommand("upload-mesh", "upload a Wavefront OBJ mesh; prints its id \"INDEX GENERATION\"");
  m->add_option("file", mesh->file, "OBJ file (v, vn, f; missing normals are smoothed)")
      ->required()
      ->check(CLI::ExistingFile);
  m->add_flag("--select", mesh->select, "make it the mirror object, in the built-in room");
  m->add_option("--room-half-size", mesh->room_half_size, "with --select: the room's half size")->capture_default_str();
  m->callback([mesh, &action] { action = [mesh](const GlobalOptions& o) { return upload_mesh(o, *mesh); }; });
}

}  // namespace envmapctl
