#include "bench_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string_view>
#include <utility>

namespace envmap::bench {

std::string fmt(double v, const char* f) {
  if (std::isnan(v)) return "–";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  std::snprintf(buf, sizeof buf, f, v);  // f is a caller's literal
#pragma GCC diagnostic pop
  return buf;
}

namespace {

int mode_order(const std::string& m) {
  static constexpr std::string_view kOrder[] = {
      "atlas", "atlas-proj", "atlas-proj-refined", "cubemap-vertex", "cubemap-pixel", "spheremap", "raytrace"};
  for (int i = 0; i < 7; ++i)
    if (m == kOrder[i]) return i;
  return 7;
}

std::vector<const CsvRow*> of_kind(const std::vector<CsvRow>& rows, std::string_view kind) {
  std::vector<const CsvRow*> out;
  for (const CsvRow& r : rows)
    if (r.get("kind") == kind) out.push_back(&r);
  return out;
}

// (x, y) points; returns x where the piecewise-linear curve through them first reaches y_target
// going along increasing x (y may rise or fall), extrapolating from the end segments when allowed.
std::optional<double> x_at(std::vector<std::pair<double, double>> pts, double y_target, bool rising, bool extrapolate) {
  std::sort(pts.begin(), pts.end());
  auto reached = [&](double y) { return rising ? y >= y_target : y <= y_target; };
  if (pts.empty()) return std::nullopt;
  if (reached(pts.front().second)) {
    if (!extrapolate || pts.size() < 2) return pts.front().first;
    const auto [x0, y0] = pts[0];
    const auto [x1, y1] = pts[1];
    if (y1 == y0) return x0;
    return x0 + (y_target - y0) * (x1 - x0) / (y1 - y0);
  }
  for (size_t i = 1; i < pts.size(); ++i) {
    if (reached(pts[i].second)) {
      const auto [x0, y0] = pts[i - 1];
      const auto [x1, y1] = pts[i];
      return x0 + (y_target - y0) * (x1 - x0) / (y1 - y0);
    }
  }
  if (!extrapolate || pts.size() < 2) return std::nullopt;
  const auto [x0, y0] = pts[pts.size() - 2];
  const auto [x1, y1] = pts.back();
  if (!(rising ? y1 > y0 : y1 < y0)) return std::nullopt;
  return x0 + (y_target - y0) * (x1 - x0) / (y1 - y0);
}

std::vector<const CsvRow*> cells(const std::vector<CsvRow>& rows, const std::string& mode, int box, int w, int h) {
  std::vector<const CsvRow*> out;
  for (const CsvRow* r : of_kind(rows, "render"))
    if (r->get("mode") == mode && r->get_double("box") == box && r->get_double("width") == w &&
        r->get_double("height") == h && r->get("quality").empty())
      out.push_back(r);
  std::sort(out.begin(), out.end(),
            [](const CsvRow* a, const CsvRow* b) { return a->get_double("triangles") < b->get_double("triangles"); });
  return out;
}

std::string res_name(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// Ratios of a series' time to cubemap-pixel's at equal PSNR, one per cubemap-pixel cell.
struct EqualPsnr {
  double worst = 0;
  int reached = 0, missed = 0;
  std::string list;  // "29.7 dB: 0.83, 44.9 dB: not reached"
};

// For each cubemap-pixel cell (time, PSNR): the curve's time to the same PSNR, interpolated in log time
// between the first of its points (in curve order) to reach it and the one before (its first already
// better: its first time, an upper bound).
EqualPsnr time_at_equal_psnr(const std::vector<const CsvRow*>& cp, const std::vector<const CsvRow*>& curve,
                             const char* column) {
  EqualPsnr out;
  for (const CsvRow* c : cp) {
    const double p = c->get_double(column), t_cp = c->get_double("frame_ms");
    std::optional<double> log_t;
    for (size_t i = 0; i < curve.size(); ++i) {
      const double pi = curve[i]->get_double(column);
      if (pi < p) continue;
      if (i == 0) {
        log_t = std::log(curve[0]->get_double("frame_ms"));
      } else {
        const double p0 = curve[i - 1]->get_double(column);
        const double l0 = std::log(curve[i - 1]->get_double("frame_ms")),
                     l1 = std::log(curve[i]->get_double("frame_ms"));
        log_t = l0 + (p - p0) * (l1 - l0) / (pi - p0);
      }
      break;
    }
    out.list += (out.list.empty() ? "" : ", ") + fmt(p, "%.1f") + " dB: ";
    if (!log_t) {
      out.list += "not reached";
      ++out.missed;
      continue;
    }
    const double ratio = std::exp(*log_t) / t_cp;
    out.worst = std::max(out.worst, ratio);
    ++out.reached;
    out.list += fmt(ratio, "%.2f");
  }
  return out;
}

// The cells no faster cell beats in PSNR, in time order: a series of many knobs (tessellation and
// bound) as one curve whose PSNR rises with its time.
std::vector<const CsvRow*> pareto_front(std::vector<const CsvRow*> cells, const char* column) {
  std::sort(cells.begin(), cells.end(),
            [](const CsvRow* a, const CsvRow* b) { return a->get_double("frame_ms") < b->get_double("frame_ms"); });
  std::vector<const CsvRow*> front;
  for (const CsvRow* r : cells) {
    const double p = r->get_double(column);
    if (std::isnan(p) || std::isinf(p)) continue;
    if (front.empty() || p > front.back()->get_double(column)) front.push_back(r);
  }
  return front;
}

std::vector<std::pair<int, int>> render_sizes(const std::vector<CsvRow>& rows) {
  std::vector<std::pair<int, int>> sizes;
  for (const CsvRow* r : of_kind(rows, "render")) {
    std::pair<int, int> s{static_cast<int>(r->get_double("width")), static_cast<int>(r->get_double("height"))};
    if (std::find(sizes.begin(), sizes.end(), s) == sizes.end()) sizes.push_back(s);
  }
  return sizes;
}

struct PsnrVariant {
  int box;
  const char* column;
  const char* label;
};
constexpr PsnrVariant kPsnrVariants[] = {{1, "psnr_db", "box on, real-room reference"},
                                         {0, "psnr_distant_db", "box off, distant-environment reference"}};

void verdict_equal_psnr(const EqualPsnr& e, const std::string& series, double best, TargetResult& t) {
  if (e.reached == 0) {
    t.measured = "not reached: " + series + " best " + fmt(best, "%.2f") + " dB (" + e.list + ")";
    t.verdict = "not met";
  } else {
    t.measured = fmt(e.worst, "%.2f") + " worst (" + e.list + ")";
    t.verdict = e.worst <= 1.0 && e.missed == 0 ? "met" : "not met";
  }
}

double best_psnr(const std::vector<const CsvRow*>& cells, const char* column) {
  double best = -1e300;
  for (const CsvRow* r : cells) best = std::max(best, r->get_double(column));
  return best;
}

// Targets (1) and (1b) ask the same question of two series (atlas-proj's tessellations; the refined
// series' tessellations and bounds, along its Pareto front): one row each, one function for both, so
// the two verdicts cannot drift apart.
struct EqualPsnrTarget {
  const char* name;    // the target's name, before ", <size>, <variant>"
  const char* mode;    // the series' cells
  const char* series;  // its name in a "not reached" verdict
  bool pareto;         // compare along the series' Pareto front (a series of many knobs)
  const char* detail;
};
constexpr EqualPsnrTarget kEqualPsnrTargets[] = {
    {"(1) atlas-proj / cubemap-pixel time at equal PSNR", "atlas-proj", "atlas-proj", false,
     "for each cubemap-pixel tessellation, its PSNR; atlas-proj's frame time to that PSNR interpolated in log time "
     "along its tessellations, over cubemap-pixel's time ('not reached': beyond atlas-proj's finest mesh)"},
    // (1b) The same with the refined series, whose points are tessellations and bounds: along its Pareto
    // front (time against PSNR over all its cells of one size and box setting).
    {"(1b) refined atlas-proj / cubemap-pixel time at equal PSNR", "atlas-proj-refined", "refined atlas-proj", true,
     "as (1), with atlas-proj-refined's cells (each tessellation of the refined series and each "
     "max_direction_error) as one curve: their Pareto front in time, interpolated in log time "
     "('not reached': beyond the series' best cell)"},
};

void target_equal_psnr(const std::vector<CsvRow>& rows, std::vector<TargetResult>& out) {
  for (const EqualPsnrTarget& target : kEqualPsnrTargets) {
    for (auto [w, h] : render_sizes(rows)) {
      for (const PsnrVariant& v : kPsnrVariants) {
        const auto cp = cells(rows, "cubemap-pixel", v.box, w, h);
        const auto series = cells(rows, target.mode, v.box, w, h);
        if (cp.empty() || series.empty()) continue;
        TargetResult t;
        t.name = std::string(target.name) + ", " + res_name(w, h) + ", " + v.label;
        t.goal = "<= 1.00";
        verdict_equal_psnr(time_at_equal_psnr(cp, target.pareto ? pareto_front(series, v.column) : series, v.column),
                           target.series, best_psnr(series, v.column), t);
        t.detail = target.detail;
        out.push_back(t);
      }
    }
  }
}

void target_quarter_triangles(const std::vector<CsvRow>& rows, std::vector<TargetResult>& out) {
  const auto render = of_kind(rows, "render");
  if (render.empty()) return;
  int w = 0, h = 0;
  for (const CsvRow* r : render)
    if (r->get("mode") == "atlas") {
      w = static_cast<int>(r->get_double("width"));
      h = static_cast<int>(r->get_double("height"));
      break;
    }
  const auto atlas = cells(rows, "atlas", 0, w, h);
  const auto proj = cells(rows, "atlas-proj", 0, w, h);
  if (atlas.empty() || proj.empty()) return;
  // Direction error (resolution independent): log-log, extrapolated along the end segments.
  {
    std::vector<std::pair<double, double>> curve;
    for (const CsvRow* r : proj)
      curve.push_back({std::log(r->get_double("triangles")), std::log(r->get_double("dir_mean_texels"))});
    TargetResult t;
    t.name = "(2) triangles atlas-proj needs for atlas's direction error (mean), box off";
    t.goal = "<= 0.25";
    double worst = 0;
    std::string list;
    for (const CsvRow* r : atlas) {
      const double e = r->get_double("dir_mean_texels");
      std::optional<double> lx = x_at(curve, std::log(e), false, true);
      if (!lx) continue;
      const double ratio = std::exp(*lx) / r->get_double("triangles");
      worst = std::max(worst, ratio);
      list += (list.empty() ? "" : ", ") + fmt(r->get_double("triangles"), "%.0f") + ": " + fmt(ratio, "%.2f");
    }
    t.measured = fmt(worst, "%.2f") + " worst (per atlas tessellation: " + list + ")";
    t.verdict = worst <= 0.25 ? "met" : "not met";
    t.detail = "atlas-proj's projective mean direction error interpolated log-log over its tessellations";
    out.push_back(t);
  }
  // Image error against the distant-environment reference (interpolation alone), same resolution.
  {
    std::vector<std::pair<double, double>> curve;
    for (const CsvRow* r : proj)
      curve.push_back({std::log(r->get_double("triangles")), r->get_double("psnr_distant_db")});
    TargetResult t;
    t.name = "(2b) triangles atlas-proj needs for atlas's PSNR (distant reference, " + res_name(w, h) + "), box off";
    t.goal = "<= 0.25";
    double worst = 0;
    std::string list;
    for (const CsvRow* r : atlas) {
      std::optional<double> lx = x_at(curve, r->get_double("psnr_distant_db"), true, false);
      if (!lx) continue;
      const double ratio = std::exp(*lx) / r->get_double("triangles");
      worst = std::max(worst, ratio);
      list += (list.empty() ? "" : ", ") + fmt(r->get_double("triangles"), "%.0f") + ": " + fmt(ratio, "%.2f");
    }
    t.measured = list.empty() ? "not reached" : fmt(worst, "%.2f") + " worst (" + list + ")";
    t.verdict = list.empty() ? "not measured" : (worst <= 0.25 ? "met" : "not met");
    t.detail =
        "log-linear in triangles, no extrapolation (an atlas-proj curve already above at its coarsest gives an upper "
        "bound)";
    out.push_back(t);
  }
}

// The preset series' row of `mode` and `preset` at one size (bench_measure.cpp), or null.
const CsvRow* preset_cell(const std::vector<CsvRow>& rows, std::string_view mode, std::string_view preset, int w,
                          int h) {
  for (const CsvRow* r : of_kind(rows, "render"))
    if (r->get("mode") == mode && r->get("quality") == preset && r->get_double("width") == w &&
        r->get_double("height") == h)
      return r;
  return nullptr;
}

std::vector<std::pair<int, int>> preset_sizes(const std::vector<CsvRow>& rows) {
  std::vector<std::pair<int, int>> sizes;
  for (const CsvRow* r : of_kind(rows, "render")) {
    if (r->get("quality").empty()) continue;
    std::pair<int, int> s{static_cast<int>(r->get_double("width")), static_cast<int>(r->get_double("height"))};
    if (std::find(sizes.begin(), sizes.end(), s) == sizes.end()) sizes.push_back(s);
  }
  return sizes;
}

// "12.3 ms = 4.1 CPU + 7.9 draw + 0.3 readback": a frame's median and its split.
std::string split_text(const CsvRow& r) {
  return fmt(r.get_double("frame_ms")) + " ms = " + fmt(r.get_double("cpu_uv_ms")) + " cpu_uv + " +
         fmt(r.get_double("draw_ms")) + " draw + " + fmt(r.get_double("readback_ms")) + " readback";
}

// (6) The balanced preset's frame against the fast one's (the default frame before presets), both
// interleaved frame by frame in the preset series, atlas-proj on the daemon's default sphere.
void target_balanced_cost(const std::vector<CsvRow>& rows, std::vector<TargetResult>& out) {
  for (auto [w, h] : preset_sizes(rows)) {
    const CsvRow* fast = preset_cell(rows, "atlas-proj", "fast", w, h);
    const CsvRow* balanced = preset_cell(rows, "atlas-proj", "balanced", w, h);
    if (!fast || !balanced) continue;
    TargetResult t;
    t.name = "(6) balanced / fast frame time, atlas-proj, " + fast->get("triangles") + " triangles, " + res_name(w, h);
    t.goal = "<= 2.00";
    const double ratio = balanced->get_double("frame_ms") / fast->get_double("frame_ms");
    t.measured = fmt(ratio, "%.2f") + " (balanced " + split_text(*balanced) + "; fast " + split_text(*fast) + ")";
    t.verdict = ratio <= 2.0 ? "met" : "not met";
    t.detail =
        "medians of frames interleaved frame by frame (fast, balanced, fast, ...), the eye moving every round so that "
        "each frame generates its UVs; the split is gl::FrameTimings (CPU: UV generation and refinement; GL: draw "
        "with the supersampled resolve, and readback)";
    out.push_back(t);
  }
}

}  // namespace

std::vector<TargetResult> compute_targets(const std::vector<CsvRow>& rows) {
  std::vector<TargetResult> out;
  target_equal_psnr(rows, out);
  target_quarter_triangles(rows, out);
  target_balanced_cost(rows, out);
  for (const CsvRow* r : of_kind(rows, "uvgen")) {
    if (r->get_double("box") != 0) continue;
    TargetResult t;
    t.name = "(3) UV generation at " + fmt(r->get_double("triangles"), "%.0f") + " triangles, per core (" +
             r->get("note") + ", clipping)";
    t.goal = ">= 50 Mtris/s";
    const double v = r->get_double("uv_mtris_per_core_s");
    t.measured = fmt(v, "%.1f") + " Mtris/s per core (" + fmt(r->get_double("uv_mtris_per_s"), "%.1f") + " wall, " +
                 fmt(r->get_double("uv_threads_cpu_ratio"), "%.2f") + " cores busy)";
    t.verdict = v >= 50 ? "met" : "not met";
    t.detail = "input triangles / process CPU time of UvGenerator::generate, median";
    out.push_back(t);
  }
  auto serve = [&](int w, const std::string& path) -> const CsvRow* {
    for (const CsvRow* r : of_kind(rows, "serve"))
      if (r->get_double("width") == w && r->get("path") == path) return r;
    return nullptr;
  };
  if (const CsvRow* in = serve(512, "in-process")) {
    for (const char* path : {"daemon-inline", "daemon-memfd"}) {
      const CsvRow* d = serve(512, path);
      if (!d) continue;
      TargetResult t;
      t.name = std::string("(4) daemon / in-process frame, 512x512 raw, ") + (path + 7);
      t.goal = "<= 1.15";
      const double ratio = d->get_double("rtt_ms") / in->get_double("frame_ms");
      t.measured = fmt(ratio, "%.3f") + " (" + fmt(d->get_double("rtt_ms")) + " ms vs " +
                   fmt(in->get_double("frame_ms")) + " ms)";
      t.verdict = ratio <= 1.15 ? "met" : "not met";
      t.detail = "client round trip vs Renderer::render in the same process, interleaved frame by frame";
      out.push_back(t);
    }
  }
  if (const CsvRow* m = serve(1920, "daemon-memfd")) {
    TargetResult t;
    t.name = "(5a) 1920x1080 RGBA handed over as a memfd";
    t.goal = "<= 0.5 ms";
    const double v = m->get_double("handover_ms");
    t.measured = fmt(v, "%.3f") + " ms (round trip " + fmt(m->get_double("rtt_ms")) + " ms; client mmap + page touch " +
                 fmt(m->get_double("client_map_ms"), "%.3f") + " ms)";
    t.verdict = v <= 0.5 ? "met" : "not met";
    t.detail =
        "round trip less the daemon's own timings (render, readback); includes the memfd write and seal, "
        "the socket, and mapping and touching every page on the client";
    out.push_back(t);
    if (const CsvRow* i = serve(1920, "daemon-inline")) {
      TargetResult u;
      u.name = "(5b) 1920x1080 inline / memfd handover";
      u.goal = ">= 3";
      const double r = i->get_double("handover_ms") / v;
      u.measured = fmt(r, "%.2f") + " (" + fmt(i->get_double("handover_ms"), "%.3f") + " ms vs " + fmt(v, "%.3f") +
                   " ms; whole round trips " + fmt(i->get_double("rtt_ms") / m->get_double("rtt_ms"), "%.2f") + ")";
      u.verdict = r >= 3 ? "met" : "not met";
      u.detail = "handover medians as in (5a)";
      out.push_back(u);
    }
  }
  return out;
}

namespace {

// "2x2": samples per pixel of a row.
std::string samples_text(const CsvRow& r) {
  const std::string n = r.get("samples");
  return n.empty() ? "–" : n + "x" + n;
}

}  // namespace

// The frame print_summary's tables share: nothing where the CSV has no such rows, else the header (its
// |---| line included), a line a row, and a blank line. Each table is then only its columns.
template <class Line>
void print_table(const std::vector<const CsvRow*>& cells, const char* header, std::ostream& out, Line line) {
  if (cells.empty()) return;
  out << header;
  for (const CsvRow* r : cells) line(r);
  out << "\n";
}

void print_summary(const std::vector<CsvRow>& rows, std::ostream& out) {
  std::vector<const CsvRow*> render;
  for (const CsvRow* r : of_kind(rows, "render"))
    if (r->get("quality").empty()) render.push_back(r);  // the preset series has its own table
  std::stable_sort(render.begin(), render.end(), [](const CsvRow* a, const CsvRow* b) {
    const double pa = a->get_double("width") * a->get_double("height"),
                 pb = b->get_double("width") * b->get_double("height");
    if (pa != pb) return pa < pb;
    const int ma = mode_order(a->get("mode")), mb = mode_order(b->get("mode"));
    if (ma != mb) return ma < mb;
    if (a->get_double("box") != b->get_double("box")) return a->get_double("box") < b->get_double("box");
    if (a->get_double("triangles") != b->get_double("triangles"))
      return a->get_double("triangles") < b->get_double("triangles");
    return a->get_double("max_direction_error") > b->get_double("max_direction_error");  // coarse bound first
  });
  print_table(
      render,
      "| size | mode | box | triangles | T texels | samples | drawn | frame ms | cpu/uv | draw | readback | png | "
      "PSNR mirror dB | PSNR frame dB | PSNR mirror vs one ray dB | PSNR distant dB | max abs | dir. error texels |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
      out, [&](const CsvRow* r) {
        const double bound = r->get_double("max_direction_error");
        out << "| " << r->get("width") << "x" << r->get("height") << " | " << r->get("mode") << " | "
            << (r->get("box") == "1" ? "on" : "off") << " | " << r->get("triangles") << " | "
            << (bound > 0 ? fmt(bound) : "–") << " | " << samples_text(*r) << " | "
            << (r->get("uv_triangles_out").empty() ? "–" : r->get("uv_triangles_out")) << " | "
            << fmt(r->get_double("frame_ms")) << " | " << fmt(r->get_double("cpu_uv_ms")) << " | "
            << fmt(r->get_double("draw_ms")) << " | " << fmt(r->get_double("readback_ms")) << " | "
            << fmt(r->get_double("encode_ms")) << " | " << fmt(r->get_double("psnr_db"), "%.2f") << " | "
            << fmt(r->get_double("psnr_frame_db"), "%.2f") << " | " << fmt(r->get_double("psnr_one_ray_db"), "%.2f")
            << " | " << fmt(r->get_double("psnr_distant_db"), "%.2f") << " | " << r->get("max_abs") << " | "
            << fmt(r->get_double("dir_mean_texels")) << (r->get("dir_kind").empty() ? "" : " " + r->get("dir_kind"))
            << " |\n";
      });
  print_table(of_kind(rows, "uvgen"),
              "| UV generation | box | wall ms | Mtris/s | Mtris/s per core | cores busy | clipped | culled "
              "|\n|---|---|---|---|---|---|---|---|\n",
              out, [&](const CsvRow* r) {
                out << "| " << r->get("triangles") << " tris | " << (r->get("box") == "1" ? "on" : "off") << " | "
                    << fmt(r->get_double("cpu_uv_ms")) << " | " << fmt(r->get_double("uv_mtris_per_s")) << " | "
                    << fmt(r->get_double("uv_mtris_per_core_s")) << " | " << fmt(r->get_double("uv_threads_cpu_ratio"))
                    << " | " << r->get("uv_clipped") << " | " << r->get("uv_culled") << " |\n";
              });
  print_table(of_kind(rows, "serve"),
              "| serving | path | triangles | round trip ms | p90 | daemon's own ms | handover ms | bytes "
              "|\n|---|---|---|---|---|---|---|---|\n",
              out, [&](const CsvRow* r) {
                out << "| " << r->get("width") << "x" << r->get("height") << " raw | " << r->get("path") << " | "
                    << r->get("triangles") << " | " << fmt(r->get_double("rtt_ms")) << " | "
                    << fmt(r->get_double("rtt_p90_ms")) << " | " << fmt(r->get_double("server_ms")) << " | "
                    << fmt(r->get_double("handover_ms"), "%.3f") << " | " << r->get("image_bytes") << " |\n";
              });
}

void print_skips(const std::vector<CsvRow>& rows, std::ostream& out) {
  const std::vector<const CsvRow*> skip = of_kind(rows, "skip");  // off, then on, per skip
  if (skip.empty()) return;
  out << "| skipped work | triangles | off ms | on ms | on / off | triangles drawn off / on | measured on |\n"
      << "|---|---|---|---|---|---|---|\n";
  for (size_t i = 0; i + 1 < skip.size(); i += 2) {
    const CsvRow& off = *skip[i];
    const CsvRow& on = *skip[i + 1];
    const double a = off.get_double("frame_ms"), b = on.get_double("frame_ms");
    out << "| " << off.get("skip") << " | " << off.get("triangles") << " | " << fmt(a) << " | " << fmt(b) << " | "
        << fmt(b / a) << " | " << off.get("uv_triangles_out") << " / " << on.get("uv_triangles_out") << " | "
        << off.get("note") << " |\n";
  }
  out << "\n";
}

void print_targets(const std::vector<TargetResult>& targets, std::ostream& out) {
  if (targets.empty()) return;
  out << "| target | goal | measured | verdict |\n|---|---|---|---|\n";
  for (const TargetResult& t : targets)
    out << "| " << t.name << " | " << t.goal << " | " << t.measured << " | " << t.verdict << " |\n";
  out << "\n";
  for (const TargetResult& t : targets) out << "- " << t.name << ": " << t.detail << "\n";
}

}  // namespace envmap::bench
