// The quality presets' part of envmap-bench's markdown, all of it computed from the run's own rows:
// every GL mode x preset against the converged reference, what the balanced frame costs against the
// fast one split into CPU and GL time, and refined, supersampled atlas-proj against cubemap-pixel at
// equal error.
#pragma once

#include <ostream>
#include <vector>

#include "bench_csv.h"

namespace envmap::bench {

// The preset series' table (bench_measure.cpp) and, per size, the mode x preset accuracy matrix.
void print_presets(const std::vector<CsvRow>& rows, std::ostream& out);
// Balanced against fast, atlas-proj, per size: the frame split into its CPU part (UV generation and
// refinement) and its GL part (draw, the supersampled resolve, readback), and what a GPU would move.
void print_preset_cost(const std::vector<CsvRow>& rows, std::ostream& out);
// Each supersampled cell of one mode (atlas-proj refined; cubemap-pixel) next to the other mode's
// cheapest cell at the same size with that mirror PSNR or better (or, none reaching it, its best),
// the faster named, and why from the time split.
void print_atlas_vs_cubemap(const std::vector<CsvRow>& rows, std::ostream& out);

}  // namespace envmap::bench
