// The measurements of envmap-bench, each filling CSV rows (bench_csv.h):
//   render grid  every mode x box x tessellation x resolution, in-process, with its image error
//                against the converged ray-traced reference (GridSettings::reference_samples) and
//                its direction error, and the ray tracer's own time; then the refined series
//                (atlas-proj, each error bound, on the coarse meshes); then the preset series (every
//                GL mode x quality preset on the daemon's default sphere);
//   uvgen        UV generation alone at a large mesh (input triangles per second per core);
//   serve        the same poses through envmapd over its Unix socket, inline and memfd, next to the
//                same frame rendered in-process in the same loop.
// Progress goes to the `log` stream (stderr); nothing here writes to stdout.
#pragma once

#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "bench_csv.h"
#include "bench_grid.h"
#include "common/result.h"
#include "geometry/scene.h"
#include "gl/renderer.h"

namespace envmap::bench {

struct RunOptions {
  GridSettings grid;
  std::string backend = "auto";  // in-process GL backend (context.h)
  std::string daemon_backend = "egl-surfaceless";
  std::string envmapd_binary;
  bool cull_backfaces = true;  // the grid's and uvgen's UV generation
};

// Consecutive frames alternate between the pose's eye and one moved by this much, so that every
// timed atlas frame generates its UVs (a viewer in motion) instead of reusing the last buffer.
// 1e-4 of a 5-unit room changes nothing visible; errors are measured at the exact pose.
inline constexpr float kEyeJitter = 1e-4f;

// The mode column of the refined series: atlas-proj with UvOptions::max_direction_error set (the
// max_direction_error column), on GridSettings::refine_triangles.
inline constexpr std::string_view kRefinedSeries = "atlas-proj-refined";

inline Pose jittered(const Pose& pose, int frame) {
  Pose p = pose;
  if (frame % 2 == 1) p.eye.x += kEyeJitter;
  return p;
}

// An in-process renderer of `options` holding `environment` and `mirror`: where the serving
// measurement's twin, the skipped-work pairs (bench_skips.h) and the readback ways (bench_readback.h)
// start from.
Result<std::unique_ptr<gl::Renderer>> scene_renderer(const gl::RendererOptions& options,
                                                     const gl::Environment& environment,
                                                     const gl::MirrorGeometry& mirror);

// `gl_renderer`: the in-process context's description (gl::Context::describe), for the provenance.
Status run_render_grid(const RunOptions& options, std::vector<CsvRow>& rows, std::ostream& log,
                       std::string& gl_renderer);
Status run_uvgen(const RunOptions& options, std::vector<CsvRow>& rows, std::ostream& log);
Status run_serve(const RunOptions& options, std::vector<CsvRow>& rows, std::ostream& log);

}  // namespace envmap::bench
