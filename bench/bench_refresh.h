// The refresh of a dynamic environment (a camera feeding some faces): on one in-process renderer, a
// whole Renderer::set_environment against update_environment_faces with 1, 3 and 6 changed faces, at
// each face size. Each call is timed with a glFinish after it (so the driver's copy counts), warm-up
// calls first, then the median of the timed ones. Rows of kind "refresh" go to their own CSV
// (bench_csv.h columns refresh_call, faces_changed, upload_ms), a markdown table to `out`, progress to
// `log`.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "common/result.h"

namespace envmap::bench {

struct RefreshOptions {
  std::string backend = "auto";  // in-process GL backend (context.h)
  std::string setting;           // the CSV's setting column
  std::vector<int> face_sizes = {256, 512};
  int warmup = 2;
  int repetitions = 5;  // timed calls per cell
};

Status run_refresh(const RefreshOptions& options, const std::string& csv_path, std::ostream& out, std::ostream& log);

}  // namespace envmap::bench
