// envmapctl atlas: the daemon's atlas texture (get_atlas, version 2), level 0 or a mip level
// (--level), to a file, PNG by default, and its size, layout, face size, gutter (level 0's: what
// get_uvs names), level and environment generation on stdout ("name value" lines), so a thin client's
// script knows which get_uvs options match it. A memfd atlas is released once written out.
#include <cinttypes>
#include <cstdio>

#include "cli.h"
#include "file_io.h"
#include "memfd_release.h"
#include "subcommand.h"

namespace envmapctl {
namespace p = envmap::protocol;

namespace {

struct AtlasArgs {
  std::string output;
  bool memfd = false;
  bool raw = false;
  uint32_t level = 0;
};

int run_atlas(envmapd::Client& client, const AtlasArgs& args) {
  envmapd::Expected<envmapd::Atlas> atlas =
      client.get_atlas({.format = args.raw ? p::ImageFormat::RawRgba8 : p::ImageFormat::Png,
                        .delivery = args.memfd ? p::Delivery::Memfd : p::Delivery::Inline,
                        .level = args.level});
  if (!atlas) return report(atlas.error());
  std::string why;
  if (!write_file(args.output, atlas->image.bytes(), why)) return report_failure(why);
  const p::AtlasExtent extent = atlas->info.extent();
  // On stderr when the image goes to stdout, so the two never mix.
  std::FILE* out = args.output == "-" ? stderr : stdout;
  std::fprintf(out,
               "width %" PRIu64 "\nheight %" PRIu64
               "\nlayout %s\nface_size %u\ngutter %u\nlevel %u\nenvironment_generation %" PRIu64 "\n",
               extent.width, extent.height, std::string(p::atlas_layout_name(atlas->info.atlas_layout)).c_str(),
               atlas->info.face_size, atlas->info.gutter, atlas->info.level, atlas->info.environment_generation);
  release_written_image(client, atlas->info.delivery, atlas->info.sequence, atlas->image);
  return kExitOk;
}

}  // namespace

void add_atlas_command(CLI::App& app, Action& action) {
  auto [cmd, args] = add_session_command<AtlasArgs>(
      app, action, "atlas", "fetch the daemon's atlas texture (protocol version 2) to a PNG file", run_atlas);
  cmd->add_option("-o,--output", args->output, "PNG file to write (- for stdout)")->required();
  cmd->add_flag("--memfd", args->memfd, "receive the image in a sealed memfd (Unix socket only)");
  cmd->add_flag("--raw", args->raw, "write raw RGBA8 rows (top to bottom) instead of PNG");
  cmd->add_option(
         "--level", args->level,
         "mip level: faces and gutter halved LEVEL times, gutters refilled (the daemon refuses a level whose gutter "
         "would be under one texel)")
      ->check(CLI::Range(0u, envmap::protocol::kMaxAtlasLevel));
}

}  // namespace envmapctl
