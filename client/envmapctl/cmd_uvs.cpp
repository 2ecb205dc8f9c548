// envmapctl uvs: the UV buffer of the current object for one eye, to a file.
#include <map>

#include "cli.h"
#include "file_io.h"
#include "preset_options.h"
#include "subcommand.h"
#include "uv_export.h"

namespace envmapctl {
namespace p = envmap::protocol;

namespace {

const std::map<std::string, p::UvKind> kKinds = {
    {"affine", p::UvKind::Affine}, {"projective", p::UvKind::Projective}, {"both", p::UvKind::Both}};
const std::map<std::string, p::AtlasLayout> kLayouts = {
    {"3x2", p::AtlasLayout::Grid3x2}, {"6x1", p::AtlasLayout::Strip6x1}, {"cross", p::AtlasLayout::HorizontalCross}};

struct UvsArgs {
  std::string output;
  std::string format = "binary";
  std::vector<float> eye{0.6f, 1.2f, 3.2f};
  std::vector<float> translate{0, 0, 0};
  bool no_cull = false;
  std::string kind = "both";
  std::string layout = "3x2";
  uint32_t face_size = 512;
  uint32_t gutter = 2;
  std::optional<float> max_direction_error;  // version 3; none: the daemon's setting
  std::string quality = "default";           // version 4
  std::string projection = "default";
};

template <class T>
std::vector<std::string> keys(const std::map<std::string, T>& m) {
  std::vector<std::string> out;
  for (const auto& [k, v] : m) out.push_back(k);
  return out;
}

int run_uvs(envmapd::Client& client, const UvsArgs& args) {
  const p::GetUvs request{
      .eye = vec3_of(args.eye),
      .cull_backfaces = !args.no_cull,
      .object_transform = p::Mat4f::translation(vec3_of(args.translate)),
      .uv_kind = kKinds.at(args.kind),
      .atlas_layout = kLayouts.at(args.layout),
      .face_size = args.face_size,
      .gutter = args.gutter,
      .quality = args.max_direction_error
                     ? std::optional<p::UvQuality>(p::UvQuality{.flags = p::kQualityDirectionErrorSet,
                                                                .max_direction_error = *args.max_direction_error})
                     : std::nullopt,
      .preset_quality =
          args.quality == "default" && args.projection == "default"
              ? std::nullopt
              : std::optional<p::UvPresetQuality>(p::UvPresetQuality{.preset = kQualityPresets.at(args.quality),
                                                                     .projection = kProjections.at(args.projection)})};
  envmapd::Expected<p::UvBufferReply> uvs = client.get_uvs(request);
  if (!uvs) return report(uvs.error());
  std::string why;
  bool written = false;
  if (args.format == "obj")
    written = write_file(args.output, uv_buffer_obj(uvs.value()), why);
  else if (args.format == "json")
    written = write_file(args.output, uv_buffer_json(uvs.value()), why);
  else
    written = write_file(args.output, uv_buffer_binary(uvs.value()), why);
  return written ? kExitOk : report_failure(why);
}

}  // namespace

void add_uvs_command(CLI::App& app, Action& action) {
  auto [cmd, args] = add_session_command<UvsArgs>(
      app, action, "uvs", "fetch the UV buffer of the current object for one eye position", run_uvs);
  cmd->add_option("-o,--output", args->output, "file to write (- for stdout)")->required();
  cmd->add_option("--format", args->format,
                  "binary: the uv_buffer body of SPEC.md 5.9 byte for byte; obj or json: for inspection")
      ->check(CLI::IsMember({"binary", "obj", "json"}))
      ->capture_default_str();
  cmd->add_option("--eye", args->eye, "eye position X Y Z")->expected(3)->capture_default_str();
  cmd->add_option("--translate", args->translate, "object transform: a translation X Y Z")
      ->expected(3)
      ->capture_default_str();
  cmd->add_flag("--no-cull", args->no_cull, "keep triangles facing away from the eye");
  cmd->add_option("--kind", args->kind, "texture coordinates to fill")
      ->check(CLI::IsMember(keys(kKinds)))
      ->capture_default_str();
  cmd->add_option("--layout", args->layout, "atlas arrangement")
      ->check(CLI::IsMember(keys(kLayouts)))
      ->capture_default_str();
  cmd->add_option("--face-size", args->face_size, "atlas face size, texels")->capture_default_str();
  cmd->add_option("--gutter", args->gutter, "atlas gutter, texels")->capture_default_str();
  cmd->add_option("--max-direction-error", args->max_direction_error,
                  "refine the buffer to this error, texels of a face (0: off; default: the daemon's setting; protocol "
                  "version 3)")
      ->check(CLI::Range(0.0f, p::kMaxDirectionErrorTexels));
  add_preset_options(*cmd, args->quality, args->projection);
}

}  // namespace envmapctl
