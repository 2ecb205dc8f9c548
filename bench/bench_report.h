// What envmap-bench prints to stdout: a markdown table of the render grid, the serving figures, and
// the targets (bench/README.md) computed from rows measured side by side in the same run.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "bench_csv.h"

namespace envmap::bench {

struct TargetResult {
  std::string name;      // "(1) atlas-proj vs cubemap-pixel at equal PSNR"
  std::string goal;      // "<= 1.00"
  std::string measured;  // "0.82 (256x256, box on)"
  std::string verdict;   // "met" | "not met" | "not measured"
  std::string detail;    // how it was computed, what limits it
};

// One number for a table: f is a printf format for one double (a literal); NaN prints as a dash.
std::string fmt(double v, const char* f = "%.3g");

std::vector<TargetResult> compute_targets(const std::vector<CsvRow>& rows);

void print_summary(const std::vector<CsvRow>& rows, std::ostream& out);
// The skip rows (bench_skips.h): off, on, and on/off per skip.
void print_skips(const std::vector<CsvRow>& rows, std::ostream& out);
void print_targets(const std::vector<TargetResult>& targets, std::ostream& out);

}  // namespace envmap::bench
