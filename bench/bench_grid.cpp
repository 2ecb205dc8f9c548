#include "bench_grid.h"

namespace envmap::bench {

namespace {

// The named settings as one table, a row each, rather than one branch of assignments per name: the
// rows differ only in their values, and side by side they show how the settings scale. Every field
// is given in every row (designated initializers, in declaration order), so a row reads whole without
// GridSettings' defaults. Laid out by hand (clang-format would give each field a line of its own and
// the rows would no longer read as rows). A function-local static: the vectors are not constexpr.
const std::vector<GridSettings>& named_settings() {
  // clang-format off
  static const std::vector<GridSettings> kSettings = {
      {.name = "smoke", .triangles = {200, 2000}, .resolutions = {{128, 128}},
       .warmup = 1, .repetitions = 2, .raytrace_repetitions = 1, .face_size = 128,
       .uvgen_triangles = 20000, .skip_triangles = 20000,
       .daemon = false, .daemon_triangles = 2000, .daemon_repetitions = 3,
       .refine_triangles = {200}, .refine_bounds = {0.5f},
       .reference_samples = 4, .preset_resolutions = {{128, 128}}, .preset_triangles = 4000},
      {.name = "quick", .triangles = {200, 2000, 20000, 200000}, .resolutions = {{256, 256}},
       .warmup = 1, .repetitions = 7, .raytrace_repetitions = 3, .face_size = 256,
       .uvgen_triangles = 1000000, .skip_triangles = 200000,
       .daemon = true, .daemon_triangles = 10000, .daemon_repetitions = 11,
       .refine_triangles = {2000}, .refine_bounds = {1.0f, 0.25f},
       .reference_samples = 8, .preset_resolutions = {{256, 256}}, .preset_triangles = 4000},
      {.name = "full", .triangles = {100, 1000, 10000, 100000, 1000000},
       .resolutions = {{256, 256}, {512, 512}, {1920, 1080}},
       .warmup = 2, .repetitions = 15, .raytrace_repetitions = 3, .face_size = 256,
       .uvgen_triangles = 1000000, .skip_triangles = 1000000,
       .daemon = true, .daemon_triangles = 10000, .daemon_repetitions = 31,
       .refine_triangles = {1000, 10000}, .refine_bounds = {2.0f, 1.0f, 0.5f, 0.25f, 0.1f, 0.05f},
       .reference_samples = 8, .preset_resolutions = {{512, 512}, {1920, 1080}}, .preset_triangles = 4000},
  };
  // clang-format on
  return kSettings;
}

}  // namespace

Result<GridSettings> grid_settings(std::string_view name) {
  for (const GridSettings& g : named_settings())
    if (g.name == name) return g;
  return Error{"unknown setting '" + std::string(name) + "' (smoke, quick, full)"};
}

std::vector<ModeVariant> mode_variants() {
  std::vector<ModeVariant> out;
  for (gl::RenderMode m : gl::kAllRenderModes) {
    if (m == gl::RenderMode::Raytrace) continue;
    out.push_back({m, false});
    if (gl::mode_supports_box_projection(m)) out.push_back({m, true});
  }
  out.push_back({gl::RenderMode::Raytrace, false});
  return out;
}

gl::FrameOptions preset_frame(gl::RenderMode mode, gl::QualityPreset preset, bool mipmaps) {
  const gl::QualityKnobs knobs = gl::quality_knobs(preset);
  gl::FrameOptions frame;
  frame.mode = mode;
  frame.samples_per_axis = knobs.samples_per_axis;
  if (gl::mode_uses_uv_buffer(mode)) frame.uv.max_direction_error = knobs.max_direction_error;
  frame.box_projection = knobs.box_projection_in_rooms && gl::mode_supports_box_projection(mode);
  frame.mipmapped = knobs.trilinear_where_mipmapped && mipmaps;
  return frame;
}

}  // namespace envmap::bench
