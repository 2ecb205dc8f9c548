// envmap-bench: run time against error for every render mode, with its peers in the same run.
// See bench/README.md for the grid, the columns and the targets.
//
//   envmap-bench --quick            about a minute: CI
//   envmap-bench --full             the figures of docs/benchmarks.md
//   envmap-bench --smoke --no-daemon --no-plot   a few seconds: the CTest
//
// Writes <out-dir>/envmap_bench_<setting>.csv, the markdown report next to it (.md: its provenance,
// the tables and the targets; also printed to stdout) and, unless --no-plot, the Pareto plot
// (bench/plot_pareto.py, matplotlib). Progress and errors go to stderr. Exit codes: 0 success, 1 a
// measurement failed, 2 bad usage.
// CLI11 2.1 inlines std::string moves that GCC 12's -Wnull-dereference misreads at -O2 (a false
// positive inside the library headers); the pragma covers only what is parsed here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bench_csv.h"
#include "bench_grid.h"
#include "bench_measure.h"
#include "bench_preset_report.h"
#include "bench_provenance.h"
#include "bench_readback.h"
#include "bench_refresh.h"
#include "bench_report.h"
#include "bench_skips.h"
#include "bench_stats.h"
#include "common/log.h"

#ifndef ENVMAPD_BINARY
#define ENVMAPD_BINARY "envmapd"
#endif
#ifndef ENVMAP_SOURCE_DIR
#define ENVMAP_SOURCE_DIR "."
#endif
#ifndef ENVMAP_BENCH_PLOT_SCRIPT
#define ENVMAP_BENCH_PLOT_SCRIPT "bench/plot_pareto.py"
#endif

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

int main(int argc, char** argv) {
  envmap::set_log_program("envmap-bench");
  using namespace envmap::bench;
  CLI::App app{"envmap-bench: run time against error for every render mode, in-process and through envmapd"};
  bool quick = false, full = false, smoke = false;
  auto* quick_flag =
      app.add_flag("--quick", quick, "the quick grid (default): 200, 2k, 20k triangles at 256x256, 5 repetitions");
  auto* full_flag =
      app.add_flag("--full", full, "the full grid: 100 to 1M triangles, 256x256 to 1920x1080, 15 repetitions");
  auto* smoke_flag =
      app.add_flag("--smoke", smoke, "a few seconds: 200 and 2k triangles at 128x128, 2 repetitions, no daemon");
  quick_flag->excludes(full_flag)->excludes(smoke_flag);
  full_flag->excludes(smoke_flag);
  std::string out_dir = "out/bench";
  app.add_option("--out-dir", out_dir, "where the CSV and the plot go")->capture_default_str();
  std::string csv_path;
  app.add_option("--csv", csv_path, "CSV path (default <out-dir>/envmap_bench_<setting>.csv)");
  std::string md_path;
  app.add_option("--markdown", md_path, "markdown report path (default: the CSV's, ending .md)");
  std::string plot_path;
  app.add_option("--plot", plot_path, "plot path (default <out-dir>/envmap_bench_<setting>.png)");
  bool no_plot = false, no_daemon = false, no_cull = false, no_uvgen = false, no_refresh = false;
  app.add_flag("--no-plot", no_plot, "do not run bench/plot_pareto.py");
  app.add_flag("--no-daemon", no_daemon, "skip the serving measurements (envmapd over its Unix socket)");
  app.add_flag("--no-uvgen", no_uvgen, "skip the UV-generation throughput measurement");
  app.add_flag("--no-cull", no_cull, "UV generation without back-face culling");
  bool no_skips = false;
  app.add_flag("--no-skips", no_skips, "skip the skipped-work measurements (each skip off and on)");
  bool no_readback = false;
  app.add_flag("--no-readback", no_readback,
               "skip the readback comparison (direct, pixel-buffer, pixel-buffer overlapped with the next draw)");
  app.add_flag("--no-refresh", no_refresh,
               "skip the environment refresh timings (refresh_<setting>.csv next to the CSV)");
  RunOptions run;
  app.add_option("--backend", run.backend, "in-process GL backend (auto, egl-surfaceless, osmesa, ...)")
      ->capture_default_str();
  app.add_option("--daemon-backend", run.daemon_backend, "envmapd's backend, and its in-process twin's")
      ->capture_default_str();
  run.envmapd_binary = ENVMAPD_BINARY;
  app.add_option("--envmapd", run.envmapd_binary, "the envmapd binary")->capture_default_str();
  int reps = 0;
  app.add_option("--reps", reps, "timed repetitions per cell (overrides the setting's)")->check(CLI::Range(1, 1000));
  std::vector<size_t> triangles;
  app.add_option("--triangles", triangles, "sphere tessellations (overrides the setting's)")
      ->check(CLI::Range(size_t{6}, size_t{4} << 20));
  std::string plot_script = ENVMAP_BENCH_PLOT_SCRIPT;
  app.add_option("--plot-script", plot_script, "plot_pareto.py")->capture_default_str();
  // Debian's interpreter, where python3-matplotlib lives, ahead of whatever python3 PATH finds first.
  std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  app.add_option("--python", python, "the interpreter that runs the plot script")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  const std::string setting = full ? "full" : smoke ? "smoke" : "quick";
  envmap::Result<GridSettings> grid = grid_settings(setting);
  if (!grid) {
    std::cerr << "envmap-bench: " << grid.error().message << "\n";
    return 2;
  }
  run.grid = grid.value();
  if (reps > 0) {
    run.grid.repetitions = reps;
    run.grid.raytrace_repetitions = std::min(run.grid.raytrace_repetitions, reps);
    run.grid.daemon_repetitions = std::max(3, 2 * reps + 1);
  }
  if (!triangles.empty()) run.grid.triangles = triangles;
  if (no_daemon) run.grid.daemon = false;
  if (no_uvgen) run.grid.uvgen_triangles = 0;
  if (no_skips) run.grid.skip_triangles = 0;
  run.cull_backfaces = !no_cull;

  if (csv_path.empty()) csv_path = out_dir + "/envmap_bench_" + setting + ".csv";
  if (md_path.empty()) md_path = std::filesystem::path(csv_path).replace_extension(".md").string();
  if (plot_path.empty()) plot_path = out_dir + "/envmap_bench_" + setting + ".png";
  std::error_code ec;
  for (const std::string& p : {csv_path, md_path, plot_path}) {
    const std::filesystem::path parent = std::filesystem::path(p).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  }

  Provenance provenance = collect_provenance(argc, argv, ENVMAP_SOURCE_DIR);
  const Clock::time_point start = Clock::now();
  std::vector<CsvRow> rows;
  auto fail = [&](const char* what, const envmap::Error& e) {
    std::cerr << "envmap-bench: " << what << ": " << e.message << "\n";
    (void)write_csv(csv_path, rows);  // what was measured so far
    return 1;
  };
  if (envmap::Status s = run_render_grid(run, rows, std::cerr, provenance.gl_renderer); !s)
    return fail("render grid", s.error());
  if (envmap::Status s = run_uvgen(run, rows, std::cerr); !s) return fail("uv generation", s.error());
  if (envmap::Status s = run_serve(run, rows, std::cerr); !s) return fail("serving", s.error());
  if (envmap::Status s = run_skips(run, rows, std::cerr); !s) return fail("skipped work", s.error());
  std::ostringstream readback_table;
  if (!no_readback) {
    ReadbackOptions readback{
        .backend = run.backend, .setting = setting, .repetitions = std::max(9, 3 * run.grid.repetitions)};
    if (smoke) {  // seconds, not minutes: the grid's own size
      readback.triangles = 2000;
      readback.resolutions = {{128, 128}};
      readback.warmup = 1;
    }
    if (envmap::Status s = run_readback(readback, rows, readback_table, std::cerr); !s)
      return fail("readback", s.error());
  }
  if (envmap::Status s = write_csv(csv_path, rows); !s) return fail("csv", s.error());

  std::ostringstream md;
  md << "# envmap-bench --" << setting << "\n\n";
  print_provenance(provenance, md);
  print_summary(rows, md);
  print_presets(rows, md);
  print_preset_cost(rows, md);
  print_atlas_vs_cubemap(rows, md);
  md << "## Skipped work (off and on side by side in this run)\n\n";
  print_skips(rows, md);
  md << "## Targets (measured side by side in this run)\n\n";
  print_targets(compute_targets(rows), md);
  if (!no_readback) md << "\n" << readback_table.str();
  md << "\nCSV: " << csv_path << "\n";
  if (!no_refresh) {
    const RefreshOptions refresh{
        .backend = run.backend, .setting = setting, .repetitions = std::max(3, run.grid.repetitions)};
    const std::string refresh_csv =
        (std::filesystem::path(csv_path).parent_path() / ("refresh_" + setting + ".csv")).string();
    md << "\n";
    if (envmap::Status s = run_refresh(refresh, refresh_csv, md, std::cerr); !s) return fail("refresh", s.error());
  }
  {
    std::ofstream f(md_path, std::ios::trunc);
    f << md.str();
    if (!f.flush()) {
      std::cerr << "envmap-bench: cannot write " << md_path << "\n";
      return 1;
    }
  }
  std::cout << md.str() << "markdown: " << md_path << "\n";
  if (!no_plot) {
    const std::string cmd = shell_quote(python) + " " + shell_quote(plot_script) + " " + shell_quote(csv_path) + " " +
                            shell_quote(plot_path);
    if (std::system(cmd.c_str()) == 0)
      std::cout << "plot: " << plot_path << "\n";
    else
      std::cerr << "envmap-bench: warning: plotting failed (python3-matplotlib installed?): " << cmd << "\n";
  }
  std::cerr << "envmap-bench: done in " << ms_between(start, Clock::now()) / 1000.0 << " s\n";
  return 0;
}
