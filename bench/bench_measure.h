// The measurements of envmap-bench, each filling CSV rows (bench_csv.h):
//   render grid  every mode x box x tessellation x resolution, in-process, with its image and
//                direction error against the ray-traced reference, and the ray tracer's own time;
//   uvgen        UV generation alone at a large mesh (input triangles per second per core);
//   serve        the same poses through envmapd over its Unix socket, inline and memfd, next to the
//                same frame rendered in-process in the same loop.
// Progress goes to the `log` stream (stderr); nothing here writes to stdout.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "bench_csv.h"
#include "bench_grid.h"
#include "geometry/result.h"

namespace envmap::bench {

struct RunOptions {
  GridSettings grid;
  std::string backend = "auto";                 // in-process GL backend (context.h)
  std::string daemon_backend = "egl-surfaceless";
  std::string envmapd_binary;
  bool cull_backfaces = true;                   // the grid's and uvgen's UV generation
};

Status run_render_grid(const RunOptions& options, std::vector<CsvRow>& rows, std::ostream& log);
Status run_uvgen(const RunOptions& options, std::vector<CsvRow>& rows, std::ostream& log);
Status run_serve(const RunOptions& options, std::vector<CsvRow>& rows, std::ostream& log);

}  // namespace envmap::bench
