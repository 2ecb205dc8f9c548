// Readback: how a frame leaves GL (gl/renderer.h ReadbackMode), on one in-process renderer per way,
// at each resolution, in atlas-proj with a moving eye (every frame makes its UV buffer, as a viewer
// in motion does):
//   direct                   render_into: draw, glFinish, glReadPixels into the destination;
//   pixel-buffer             render_into with pixel-buffer readback: draw, readback into a pixel
//                            buffer, wait, map and copy (the same frame, one copy more);
//   pixel-buffer-overlapped  start_frame of frame N+1, then finish_frame of frame N: the daemon's
//                            deferred readback, where one frame's copy runs while the next draws.
// The figures are the frame period (median of the timed frames, after warm-up; for the overlapped
// way, the time from one finished frame to the next) and the renderer's readback time
// (FrameTimings::readback_ms: glReadPixels, or starting the copy plus finish_frame's wait, map and
// copy). Rows of kind "readback" (bench_csv.h, column
// path) go to the run's CSV, a markdown table with each way's ratio to direct to `out`.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "bench_csv.h"
#include "common/result.h"

namespace envmap::bench {

struct ReadbackOptions {
  std::string backend = "auto";  // in-process GL backend (context.h)
  std::string setting;           // the CSV's setting column
  size_t triangles = 100000;
  std::vector<std::pair<int, int>> resolutions = {{512, 512}, {1920, 1080}};
  int warmup = 3;
  int repetitions = 15;
};

Status run_readback(const ReadbackOptions& options, std::vector<CsvRow>& rows, std::ostream& out, std::ostream& log);

}  // namespace envmap::bench
