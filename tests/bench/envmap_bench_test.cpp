// envmap-bench --smoke: the tool runs, and its CSV has the documented columns and finite values, the
// refined series included (its bound in max_direction_error, more triangles drawn than plain atlas-proj)
// and the preset series (every GL mode x preset, with the preset's knobs); its markdown starts with the
// provenance and carries the cost target and the atlas-proj / cubemap-pixel comparison.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#ifndef ENVMAP_BENCH_BINARY
#error "ENVMAP_BENCH_BINARY must name the envmap-bench executable"
#endif

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (char c : line) {
    if (c == '"')
      quoted = !quoted;
    else if (c == ',' && !quoted) {
      out.push_back(field);
      field.clear();
    } else
      field += c;
  }
  out.push_back(field);
  return out;
}

// Column name -> its position in a CSV header.
std::map<std::string, size_t> column_index(const std::vector<std::string>& header) {
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  return col;
}

bool finite_number(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(v);
}

std::string out_dir() {
  const std::filesystem::path dir = std::filesystem::path(ENVMAP_TEST_OUTPUT_DIR) / "envmap_bench";
  std::filesystem::create_directories(dir);
  return dir.string();
}

// Both smoke tests run envmap-bench the same way and differ only in its options: `args`, its stdout
// into dir/smoke.out and its log into dir/smoke.log (named when it fails). The markdown report is
// the file it writes next to the CSV.
void run_bench(const std::string& dir, const std::string& args) {
  const std::string cmd =
      std::string(ENVMAP_BENCH_BINARY) + " " + args + " > '" + dir + "/smoke.out' 2> '" + dir + "/smoke.log'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << dir << "/smoke.log";
}

// A CSV the bench wrote, read up to its first row: the header and each column's position in it.
struct CsvFile {
  std::ifstream in;
  std::vector<std::string> header;
  std::map<std::string, size_t> col;
};

// Opens `path` into `csv` and reads its header, which must have every column of `required`: the one
// way both smoke tests check that a CSV exists and has its documented columns.
void open_csv(const std::string& path, const std::vector<std::string>& required, CsvFile& csv) {
  csv.in.open(path);
  ASSERT_TRUE(csv.in) << path;
  std::string line;
  ASSERT_TRUE(std::getline(csv.in, line));
  csv.header = split(line);
  csv.col = column_index(csv.header);
  for (const std::string& c : required) ASSERT_TRUE(csv.col.count(c)) << "missing column " << c;
}

TEST(EnvmapBench, SmokeWritesCompleteFiniteCsv) {
  const std::string dir = out_dir();
  const std::string csv = dir + "/smoke.csv";
  std::filesystem::remove(csv);
  ASSERT_NO_FATAL_FAILURE(run_bench(dir, "--smoke --no-daemon --no-plot --csv '" + csv + "'"));

  const std::vector<std::string> columns = {"kind",
                                            "mode",
                                            "box",
                                            "triangles",
                                            "width",
                                            "height",
                                            "frame_ms",
                                            "cpu_uv_ms",
                                            "draw_ms",
                                            "readback_ms",
                                            "encode_ms",
                                            "frame_png_ms",
                                            "psnr_db",
                                            "max_abs",
                                            "psnr_distant_db",
                                            "max_abs_distant",
                                            "dir_mean_texels",
                                            "dir_max_texels",
                                            "uv_mtris_per_core_s",
                                            "rtt_ms",
                                            "handover_ms",
                                            "max_direction_error",
                                            "uv_triangles_out",
                                            "quality",
                                            "samples",
                                            "psnr_frame_db",
                                            "psnr_one_ray_db"};
  CsvFile f;
  ASSERT_NO_FATAL_FAILURE(open_csv(csv, columns, f));
  std::string line;

  std::set<std::string> modes_seen, skips_seen;
  std::map<std::string, std::array<double, 2>> culled_out;   // skip -> triangles drawn off, on
  std::map<std::string, double> refined_drawn, plain_drawn;  // "triangles box" -> uv_triangles_out
  int uvgen_rows = 0;
  std::set<std::string> readback_ways;
  std::set<std::string> presets_seen;  // "mode preset"
  int raytrace_rows = 0;
  while (std::getline(f.in, line)) {
    const std::vector<std::string> row = split(line);
    ASSERT_EQ(row.size(), f.header.size()) << line;
    auto at = [&](const char* c) { return row[f.col[c]]; };
    // Every non-empty numeric cell is finite (a PSNR of identical images would be "inf": none here).
    for (const char* c : {"frame_ms", "cpu_uv_ms", "draw_ms", "readback_ms", "encode_ms", "psnr_db", "psnr_distant_db",
                          "dir_mean_texels", "uv_mtris_per_core_s"})
      if (!at(c).empty()) {
        EXPECT_TRUE(finite_number(at(c))) << c << " = " << at(c) << " in " << line;
      }
    if (at("kind") == "render" && !at("quality").empty()) {
      // The preset series: the preset's knobs in the row, and every error against the reference finite.
      presets_seen.insert(at("mode") + " " + at("quality"));
      const std::string q = at("quality");
      EXPECT_EQ(at("samples"), q == "fast" ? "1" : q == "balanced" ? "2" : "4") << line;
      const bool uv_mode = at("mode") == "atlas" || at("mode") == "atlas-proj";
      const double bound = std::strtod(at("max_direction_error").c_str(), nullptr);
      EXPECT_EQ(bound > 0.0, uv_mode && q != "fast") << line;
      const bool has_box = at("mode") != "spheremap";
      EXPECT_EQ(at("box"), has_box && q != "fast" ? "1" : "0") << line;
      for (const char* c : {"frame_ms", "cpu_uv_ms", "draw_ms", "readback_ms", "psnr_db", "psnr_frame_db",
                            "psnr_one_ray_db", "psnr_distant_db"})
        EXPECT_TRUE(finite_number(at(c))) << c << " in " << line;
      if (uv_mode) {
        EXPECT_TRUE(finite_number(at("dir_mean_texels"))) << line;
      }
      continue;
    }
    if (at("kind") == "render") {
      modes_seen.insert(at("mode") + (at("box") == "1" ? "+box" : ""));
      EXPECT_TRUE(finite_number(at("frame_ms"))) << line;
      EXPECT_GT(std::strtod(at("frame_ms").c_str(), nullptr), 0.0) << line;
      if (at("mode") == "raytrace") {
        ++raytrace_rows;
        EXPECT_TRUE(finite_number(at("psnr_distant_db"))) << line;
        // The one-ray trace is measured against the reference; the reference is not against itself.
        EXPECT_EQ(finite_number(at("psnr_db")), at("samples") == "1") << line;
        continue;
      }
      EXPECT_EQ(at("samples"), "1") << line;
      for (const char* c : {"cpu_uv_ms", "draw_ms", "readback_ms", "encode_ms", "psnr_db", "max_abs", "psnr_frame_db",
                            "psnr_one_ray_db", "psnr_distant_db"})
        EXPECT_TRUE(finite_number(at(c))) << c << " in " << line;
      if (at("mode") == "atlas" || at("mode") == "atlas-proj" || at("mode") == "cubemap-vertex") {
        EXPECT_TRUE(finite_number(at("dir_mean_texels"))) << line;
      }
      // The refined series carries its bound; every other GL row says refinement was off.
      const double bound = std::strtod(at("max_direction_error").c_str(), nullptr);
      EXPECT_TRUE(finite_number(at("max_direction_error"))) << line;
      if (at("mode") == "atlas-proj-refined") {
        EXPECT_GT(bound, 0.0) << line;
        EXPECT_TRUE(finite_number(at("dir_mean_texels"))) << line;
        EXPECT_GT(std::strtod(at("uv_triangles_out").c_str(), nullptr), 0.0) << line;
        refined_drawn[at("triangles") + " " + at("box")] = std::strtod(at("uv_triangles_out").c_str(), nullptr);
      } else {
        EXPECT_EQ(bound, 0.0) << line;
        if (at("mode") == "atlas-proj")
          plain_drawn[at("triangles") + " " + at("box")] = std::strtod(at("uv_triangles_out").c_str(), nullptr);
      }
    } else if (at("kind") == "uvgen") {
      ++uvgen_rows;
      EXPECT_TRUE(finite_number(at("uv_mtris_per_core_s"))) << line;
    } else if (at("kind") == "readback") {
      readback_ways.insert(at("path"));
      EXPECT_GT(std::strtod(at("frame_ms").c_str(), nullptr), 0.0) << line;
    } else if (at("kind") == "skip") {
      skips_seen.insert(at("skip") + " " + at("enabled"));
      EXPECT_TRUE(finite_number(at("frame_ms"))) << line;
      EXPECT_GT(std::strtod(at("frame_ms").c_str(), nullptr), 0.0) << line;
      EXPECT_TRUE(finite_number(at("uv_triangles_out"))) << line;
      if (at("skip") == "view-frustum culling" || at("skip") == "back-face culling")
        culled_out[at("skip")][at("enabled") == "1"] = std::strtod(at("uv_triangles_out").c_str(), nullptr);
    }
  }
  for (const char* skip :
       {"view-frustum culling", "back-face culling", "one-face fast path", "UV buffer reuse", "threads"})
    for (const char* enabled : {"0", "1"})
      EXPECT_TRUE(skips_seen.count(std::string(skip) + " " + enabled)) << "no skip row for " << skip << " " << enabled;
  for (const auto& [skip, out] : culled_out) EXPECT_LT(out[1], out[0]) << skip << " on must draw fewer triangles";
  for (const char* m :
       {"atlas", "atlas+box", "atlas-proj", "atlas-proj+box", "cubemap-vertex", "cubemap-vertex+box", "cubemap-pixel",
        "cubemap-pixel+box", "spheremap", "raytrace", "atlas-proj-refined", "atlas-proj-refined+box"})
    EXPECT_TRUE(modes_seen.count(m)) << "no row for " << m;
  // The refinement split something on the coarse mesh: more triangles drawn than plain atlas-proj.
  ASSERT_FALSE(refined_drawn.empty());
  for (const auto& [cell, drawn] : refined_drawn) {
    ASSERT_TRUE(plain_drawn.count(cell)) << "no plain atlas-proj row for " << cell;
    EXPECT_GT(drawn, plain_drawn[cell]) << cell;
  }
  EXPECT_EQ(raytrace_rows, 2);  // one ray, and the reference
  for (const char* m : {"atlas", "atlas-proj", "cubemap-vertex", "cubemap-pixel", "spheremap"})
    for (const char* q : {"fast", "balanced", "reference"})
      EXPECT_TRUE(presets_seen.count(std::string(m) + " " + q)) << "no preset row for " << m << " " << q;
  // The report next to the CSV: its provenance first, then the targets and the comparisons.
  std::ifstream md(dir + "/smoke.md");
  std::string report, md_line;
  while (std::getline(md, md_line)) report += md_line + "\n";
  EXPECT_EQ(report.rfind("# envmap-bench --smoke\n\n- command: `", 0), 0u) << report.substr(0, 200);
  for (const char* text :
       {"- date: ", "- commit: ", "- CPU: ", "- GL renderer: ",
        "(1b) refined atlas-proj / cubemap-pixel time at equal PSNR", "(6) balanced / fast frame time, atlas-proj",
        "## Quality presets", "## Refined, supersampled atlas-proj against cubemap-pixel at equal error"})
    EXPECT_NE(report.find(text), std::string::npos) << text;
  EXPECT_EQ(uvgen_rows, 4);  // box off and on, one thread and one per hardware thread
  EXPECT_EQ(readback_ways, (std::set<std::string>{"direct", "pixel-buffer", "pixel-buffer-overlapped"}));
}

// The environment refresh rows, next to the main CSV: a whole upload and 1, 3, 6 changed faces at
// both face sizes, each with a finite positive time.
TEST(EnvmapBench, SmokeWritesTheRefreshCsv) {
  const std::string dir = out_dir() + "/refresh";
  std::filesystem::create_directories(dir);
  const std::string csv = dir + "/refresh_smoke.csv";
  std::filesystem::remove(csv);
  ASSERT_NO_FATAL_FAILURE(
      run_bench(dir, "--smoke --no-daemon --no-uvgen --no-plot --triangles 200 --csv '" + dir + "/smoke.csv'"));
  CsvFile f;
  ASSERT_NO_FATAL_FAILURE(open_csv(csv, {"kind", "face_size", "refresh_call", "faces_changed", "upload_ms"}, f));
  std::set<std::string> cells;
  std::string line;
  while (std::getline(f.in, line)) {
    const std::vector<std::string> row = split(line);
    ASSERT_EQ(row.size(), f.header.size()) << line;
    EXPECT_EQ(row[f.col["kind"]], "refresh");
    EXPECT_TRUE(finite_number(row[f.col["upload_ms"]])) << line;
    EXPECT_GT(std::strtod(row[f.col["upload_ms"]].c_str(), nullptr), 0.0) << line;
    cells.insert(row[f.col["face_size"]] + " " + row[f.col["refresh_call"]] + " " + row[f.col["faces_changed"]]);
  }
  for (const char* size : {"256", "512"})
    for (const char* cell : {"set_environment 6", "update_faces 1", "update_faces 3", "update_faces 6"})
      EXPECT_TRUE(cells.count(std::string(size) + " " + cell)) << "no row for " << size << " " << cell;
}

TEST(EnvmapBench, BadUsageExitsTwo) {
  const std::string cmd = std::string(ENVMAP_BENCH_BINARY) + " --quick --full > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
}

}  // namespace
