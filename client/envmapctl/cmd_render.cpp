// envmapctl render: one frame of the current scene, as PNG, to a file. A memfd frame is released once
// written out (version 2: SPEC.md §6.1), as every client should: map, use, unmap, close, release.
#include <map>

#include "cli.h"
#include "file_io.h"
#include "memfd_release.h"
#include "preset_options.h"
#include "subcommand.h"

namespace envmapctl {
namespace p = envmap::protocol;

namespace {

const std::map<std::string, p::RenderMode> kModes = {{"atlas", p::RenderMode::Atlas},
                                                     {"atlas-proj", p::RenderMode::AtlasProj},
                                                     {"cubemap-vertex", p::RenderMode::CubemapVertex},
                                                     {"cubemap-pixel", p::RenderMode::CubemapPixel},
                                                     {"spheremap", p::RenderMode::Spheremap},
                                                     {"raytrace", p::RenderMode::Raytrace}};

struct RenderArgs {
  std::string output;
  std::vector<float> eye{0.6f, 1.2f, 3.2f}, target{0, 0, 0}, up{0, 1, 0};
  float fov = 50.0f;
  uint32_t width = 512, height = 512;
  std::string mode = "atlas-proj";
  bool box_projection = false;
  bool memfd = false;
  bool raw = false;
  // Version 3's quality (SPEC.md §5.6); none given: the version 2 request, the daemon's settings.
  std::optional<float> max_direction_error;
  std::string filter = "default";
  uint32_t reference_samples = 0;
  bool exact_pose = false;
  // Version 4's preset, projection and samples; none given: no preset fields, the daemon's settings.
  std::string quality = "default";
  std::string projection = "default";
  uint32_t samples = 0;
};

const std::map<std::string, p::TextureFilter> kFilters = {{"default", p::TextureFilter::Default},
                                                          {"bilinear", p::TextureFilter::Bilinear},
                                                          {"trilinear", p::TextureFilter::Trilinear}};

// A quality only when one was asked for, so that a plain render works with any daemon version.
std::optional<p::RenderQuality> quality_of(const RenderArgs& args) {
  if (!args.max_direction_error && args.filter == "default" && args.reference_samples == 0 && !args.exact_pose)
    return std::nullopt;
  p::RenderQuality q{.texture_filter = kFilters.at(args.filter), .reference_samples = args.reference_samples};
  if (args.exact_pose) q.flags |= p::kQualityExactPose;
  if (args.max_direction_error) {
    q.flags |= p::kQualityDirectionErrorSet;
    q.max_direction_error = *args.max_direction_error;
  }
  return q;
}

// A preset only when one of its fields was asked for, as quality_of.
std::optional<p::RenderPresetQuality> preset_of(const RenderArgs& args) {
  if (args.quality == "default" && args.projection == "default" && args.samples == 0) return std::nullopt;
  return p::RenderPresetQuality{.preset = kQualityPresets.at(args.quality),
                                .projection = kProjections.at(args.projection),
                                .samples_per_axis = args.samples};
}

int run_render(envmapd::Client& client, const RenderArgs& args) {
  const p::Render request{.eye = vec3_of(args.eye),
                          .target = vec3_of(args.target),
                          .up = vec3_of(args.up),
                          .vertical_fov_deg = args.fov,
                          .width = args.width,
                          .height = args.height,
                          .mode = kModes.at(args.mode),
                          .box_projection = args.box_projection,
                          .format = args.raw ? p::ImageFormat::RawRgba8 : p::ImageFormat::Png,
                          .delivery = args.memfd ? p::Delivery::Memfd : p::Delivery::Inline,
                          .quality = quality_of(args),
                          .preset_quality = preset_of(args)};
  envmapd::Expected<envmapd::Frame> frame = client.render(request);
  if (!frame) return report(frame.error());
  std::string why;
  if (!write_file(args.output, frame->image.bytes(), why)) return report_failure(why);
  release_written_image(client, frame->info.delivery, frame->info.sequence, frame->image);
  return kExitOk;
}

}  // namespace

void add_render_command(CLI::App& app, Action& action) {
  auto [cmd, args] = add_session_command<RenderArgs>(app, action, "render",
                                                     "render one frame of the current scene to a PNG file", run_render);
  cmd->add_option("-o,--output", args->output, "PNG file to write (- for stdout)")->required();
  cmd->add_option("--eye", args->eye, "eye position X Y Z")->expected(3)->capture_default_str();
  cmd->add_option("--target", args->target, "point looked at X Y Z")->expected(3)->capture_default_str();
  cmd->add_option("--up", args->up, "up direction X Y Z")->expected(3)->capture_default_str();
  cmd->add_option("--fov", args->fov, "vertical field of view, degrees")->capture_default_str();
  cmd->add_option("--width", args->width, "pixels")->capture_default_str();
  cmd->add_option("--height", args->height, "pixels")->capture_default_str();
  std::vector<std::string> names;
  for (const auto& [name, mode] : kModes) names.push_back(name);
  cmd->add_option("--mode", args->mode, "render mode")->check(CLI::IsMember(names))->capture_default_str();
  cmd->add_flag("--box-projection", args->box_projection, "parallax-correct reflections against the room's box");
  cmd->add_flag("--memfd", args->memfd, "receive the image in a sealed memfd (Unix socket only)");
  cmd->add_flag("--raw", args->raw, "write raw RGBA8 rows (top to bottom) instead of PNG");
  // Version 3 (a daemon that speaks only 1 or 2 gets none of these: envmapctl says so and sends nothing).
  cmd->add_option(
         "--max-direction-error", args->max_direction_error,
         "refine the atlas modes' UV buffer to this error, texels of a face (0: off; default: the daemon's setting)")
      ->check(CLI::Range(0.0f, p::kMaxDirectionErrorTexels));
  std::vector<std::string> filters;
  for (const auto& [name, filter] : kFilters) filters.push_back(name);
  cmd->add_option("--filter", args->filter, "texture filter: default (the daemon's --mipmaps), bilinear, trilinear")
      ->check(CLI::IsMember(filters))
      ->capture_default_str();
  cmd->add_option("--reference-samples", args->reference_samples, "raytrace: N x N rays per pixel (1..8)")
      ->check(CLI::Range(1u, p::kMaxReferenceSamples));
  cmd->add_flag("--exact-pose", args->exact_pose,
                "draw this pose even where it is the kiosk's default pose (no preset substitution)");
  // Version 4.
  add_preset_options(*cmd, args->quality, args->projection);
  cmd->add_option("--samples", args->samples, "GL modes: N x N samples per pixel (1..4; default: the preset's)")
      ->check(CLI::Range(1u, p::kMaxSamplesPerAxis));
}

}  // namespace envmapctl
