#include "bench_grid.h"

namespace envmap::bench {

Result<GridSettings> grid_settings(std::string_view name) {
  GridSettings g;
  g.name = std::string(name);
  if (name == "smoke") {
    g.triangles = {200, 2000};
    g.resolutions = {{128, 128}};
    g.warmup = 1;
    g.repetitions = 2;
    g.raytrace_repetitions = 1;
    g.face_size = 128;
    g.uvgen_triangles = 20000;
    g.skip_triangles = 20000;
    g.daemon = false;
    g.daemon_triangles = 2000;
    g.daemon_repetitions = 3;
    g.refine_triangles = {200};
    g.refine_bounds = {0.5f};
  } else if (name == "quick") {
    g.triangles = {200, 2000, 20000, 200000};
    g.resolutions = {{256, 256}};
    g.warmup = 1;
    g.repetitions = 7;
    g.raytrace_repetitions = 3;
    g.uvgen_triangles = 1000000;
    g.skip_triangles = 200000;
    g.daemon_repetitions = 11;
    g.refine_triangles = {2000};
    g.refine_bounds = {1.0f, 0.25f};
  } else if (name == "full") {
    g.triangles = {100, 1000, 10000, 100000, 1000000};
    g.resolutions = {{256, 256}, {512, 512}, {1920, 1080}};
    g.warmup = 2;
    g.repetitions = 15;
    g.raytrace_repetitions = 3;
    g.uvgen_triangles = 1000000;
    g.skip_triangles = 1000000;
    g.daemon_repetitions = 31;
    g.refine_triangles = {1000, 10000};
    g.refine_bounds = {2.0f, 1.0f, 0.5f, 0.25f, 0.1f, 0.05f};
  } else {
    return Error{"unknown setting '" + std::string(name) + "' (smoke, quick, full)"};
  }
  return g;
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

}  // namespace envmap::bench
