// The work a scene does not need, each skip measured off and on side by side (CSV rows of kind
// "skip"), so that its effect is a number rather than a claim:
//   view-frustum culling   a close-up that leaves most of the mirror outside the view (frames)
//   back-face culling      UV generation at the default pose
//   one-face fast path     UV generation with every triangle sent through the clipper instead
//   UV buffer reuse        frames whose view turns with the eye fixed, against frames whose eye moves
//   threads                UV generation on one thread against one per hardware thread
// Off and on alternate within one loop, so both see the same machine; medians are reported.
#pragma once

#include <ostream>
#include <vector>

#include "bench_csv.h"
#include "bench_measure.h"
#include "common/result.h"

namespace envmap::bench {

Status run_skips(const RunOptions& options, std::vector<CsvRow>& rows, std::ostream& log);

}  // namespace envmap::bench
