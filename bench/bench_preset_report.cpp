#include "bench_preset_report.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>
#include <utility>

#include "bench_report.h"

namespace envmap::bench {

namespace {

constexpr std::string_view kPresetNames[] = {"fast", "balanced", "reference"};
constexpr std::string_view kPresetModes[] = {"atlas", "atlas-proj", "cubemap-vertex", "cubemap-pixel", "spheremap"};
// A cell within this many dB below another counts as of equal error (PSNR medians differ by noise).
constexpr double kEqualErrorDb = 0.5;

bool is_render(const CsvRow& r) { return r.get("kind") == "render"; }
bool is_preset(const CsvRow& r) { return is_render(r) && !r.get("quality").empty(); }
bool at_size(const CsvRow& r, int w, int h) { return r.get_double("width") == w && r.get_double("height") == h; }
std::string size_name(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }
double gl_ms(const CsvRow& r) { return r.get_double("draw_ms") + r.get_double("readback_ms"); }

std::vector<std::pair<int, int>> preset_sizes(const std::vector<CsvRow>& rows) {
  std::vector<std::pair<int, int>> sizes;
  for (const CsvRow& r : rows) {
    if (!is_preset(r)) continue;
    std::pair<int, int> s{static_cast<int>(r.get_double("width")), static_cast<int>(r.get_double("height"))};
    if (std::find(sizes.begin(), sizes.end(), s) == sizes.end()) sizes.push_back(s);
  }
  return sizes;
}

const CsvRow* preset_row(const std::vector<CsvRow>& rows, std::string_view mode, std::string_view preset, int w,
                         int h) {
  for (const CsvRow& r : rows)
    if (is_preset(r) && r.get("mode") == mode && r.get("quality") == preset && at_size(r, w, h)) return &r;
  return nullptr;
}

// The reference's rays per pixel along each axis: the raytrace row that is the reference.
std::string reference_samples(const std::vector<CsvRow>& rows) {
  std::string best;
  for (const CsvRow& r : rows)
    if (is_render(r) && r.get("mode") == "raytrace" && (best.empty() || r.get_double("samples") > std::stod(best)))
      best = r.get("samples");
  return best.empty() ? "?" : best;
}

// "cubemap-pixel, 10000 triangles, box on, 1x1" / "atlas-proj balanced (2x2, T 0.25, box on)".
std::string cell_name(const CsvRow& r) {
  const std::string n = r.get("samples");
  const std::string spp = n.empty() ? "1x1" : n + "x" + n;
  const double bound = r.get_double("max_direction_error");
  std::string s = r.get("mode");
  if (!r.get("quality").empty()) s += " " + r.get("quality");
  s += " (" + r.get("triangles") + " triangles, " + spp;
  if (bound > 0) s += ", T " + fmt(bound);
  s += r.get("box") == "1" ? ", box on)" : ", box off)";
  return s;
}

}  // namespace

void print_presets(const std::vector<CsvRow>& rows, std::ostream& out) {
  const std::vector<std::pair<int, int>> sizes = preset_sizes(rows);
  if (sizes.empty()) return;
  const std::string n = reference_samples(rows);
  out << "## Quality presets: every GL mode x preset, against the converged reference\n\n"
      << "The reference: the ray tracer at " << n << "x" << n
      << " rays per pixel, tracing the real room. Each preset as gl::quality_knobs and envmapd resolve it: its "
         "samples per axis, its refinement bound in the UV-buffer modes (atlas, atlas-proj), box projection where "
         "the mode has it (the built-in room is a captured room); trilinear sampling is off in every row (this "
         "renderer is made without mip chains, and the presets take trilinear only where they exist). PSNR mirror: "
         "the eroded object mask; frame: every pixel; vs one ray: the mirror against a one-ray trace, which "
         "flatters aliased frames.\n\n";
  out << "| size | mode | preset | samples | box | T texels | drawn | frame ms | cpu/uv | draw | readback | PSNR "
         "mirror dB | PSNR frame dB | PSNR mirror vs one ray dB |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (auto [w, h] : sizes)
    for (std::string_view mode : kPresetModes)
      for (std::string_view preset : kPresetNames) {
        const CsvRow* r = preset_row(rows, mode, preset, w, h);
        if (!r) continue;
        const double bound = r->get_double("max_direction_error");
        out << "| " << size_name(w, h) << " | " << mode << " | " << preset << " | " << r->get("samples") << "x"
            << r->get("samples") << " | " << (r->get("box") == "1" ? "on" : "off") << " | "
            << (bound > 0 ? fmt(bound) : "–") << " | "
            << (r->get("uv_triangles_out").empty() ? "–" : r->get("uv_triangles_out")) << " | "
            << fmt(r->get_double("frame_ms")) << " | " << fmt(r->get_double("cpu_uv_ms")) << " | "
            << fmt(r->get_double("draw_ms")) << " | " << fmt(r->get_double("readback_ms")) << " | "
            << fmt(r->get_double("psnr_db"), "%.2f") << " | " << fmt(r->get_double("psnr_frame_db"), "%.2f") << " | "
            << fmt(r->get_double("psnr_one_ray_db"), "%.2f") << " |\n";
      }
  out << "\n";
  for (auto [w, h] : sizes) {
    out << "Accuracy at " << size_name(w, h) << ", PSNR dB against the " << n << "x" << n
        << " reference, mirror / whole frame:\n\n"
        << "| mode | fast | balanced | reference |\n|---|---|---|---|\n";
    for (std::string_view mode : kPresetModes) {
      out << "| " << mode;
      for (std::string_view preset : kPresetNames) {
        const CsvRow* r = preset_row(rows, mode, preset, w, h);
        out << " | "
            << (r ? fmt(r->get_double("psnr_db"), "%.2f") + " / " + fmt(r->get_double("psnr_frame_db"), "%.2f") : "–");
      }
      out << " |\n";
    }
    out << "\n";
  }
}

void print_preset_cost(const std::vector<CsvRow>& rows, std::ostream& out) {
  bool header = false;
  for (auto [w, h] : preset_sizes(rows)) {
    const CsvRow* fast = preset_row(rows, "atlas-proj", "fast", w, h);
    const CsvRow* balanced = preset_row(rows, "atlas-proj", "balanced", w, h);
    if (!fast || !balanced) continue;
    if (!header) {
      out << "## What the balanced frame costs against the fast one (atlas-proj, interleaved in one loop)\n\n"
          << "| size | preset | frame ms | CPU: cpu_uv ms | GL: draw ms | GL: readback ms | CPU share | mirror "
             "dB | frame dB |\n|---|---|---|---|---|---|---|---|---|\n";
      header = true;
    }
    for (const CsvRow* r : {fast, balanced})
      out << "| " << size_name(w, h) << " | " << r->get("quality") << " | " << fmt(r->get_double("frame_ms")) << " | "
          << fmt(r->get_double("cpu_uv_ms")) << " | " << fmt(r->get_double("draw_ms")) << " | "
          << fmt(r->get_double("readback_ms")) << " | "
          << fmt(100.0 * r->get_double("cpu_uv_ms") / r->get_double("frame_ms"), "%.0f%%") << " | "
          << fmt(r->get_double("psnr_db"), "%.2f") << " | " << fmt(r->get_double("psnr_frame_db"), "%.2f") << " |\n";
  }
  if (!header) return;
  out << "\n";
  for (auto [w, h] : preset_sizes(rows)) {
    const CsvRow* fast = preset_row(rows, "atlas-proj", "fast", w, h);
    const CsvRow* balanced = preset_row(rows, "atlas-proj", "balanced", w, h);
    if (!fast || !balanced) continue;
    const double ratio = balanced->get_double("frame_ms") / fast->get_double("frame_ms");
    const double cpu_ratio = balanced->get_double("cpu_uv_ms") / fast->get_double("cpu_uv_ms");
    const double gl_ratio = gl_ms(*balanced) / gl_ms(*fast);
    out << "- " << size_name(w, h) << ": balanced / fast = **" << fmt(ratio, "%.2f") << "** (target <= 2.00, "
        << (ratio <= 2.0 ? "met" : "not met") << "). The CPU part (UV generation, with refinement to T "
        << fmt(balanced->get_double("max_direction_error")) << " and box projection) goes "
        << fmt(fast->get_double("cpu_uv_ms")) << " -> " << fmt(balanced->get_double("cpu_uv_ms")) << " ms ("
        << fmt(cpu_ratio, "%.2f") << "x); the GL part (draw at " << balanced->get("samples") << "x"
        << balanced->get("samples") << " samples with the resolve, and readback) " << fmt(gl_ms(*fast)) << " -> "
        << fmt(gl_ms(*balanced)) << " ms (" << fmt(gl_ratio, "%.2f") << "x).\n";
  }
  out << "\nThese are llvmpipe's figures, where GL is CPU work too. On a GPU the GL part shrinks (the "
         "supersampled draw and its resolve are what a GPU does best), the CPU part (UV generation and "
         "refinement) does not: there the ratio tends to the CPU part's ratio above, the GL part being a small "
         "share of either frame.\n\n";
}

void print_atlas_vs_cubemap(const std::vector<CsvRow>& rows, std::ostream& out) {
  const std::vector<std::pair<int, int>> sizes = preset_sizes(rows);
  if (sizes.empty()) return;
  auto atlas_family = [](const CsvRow& r) {
    return r.get("mode") == "atlas-proj" || r.get("mode") == "atlas-proj-refined";
  };
  auto cubemap_family = [](const CsvRow& r) { return r.get("mode") == "cubemap-pixel"; };
  bool header = false;
  int atlas_faster = 0, cubemap_faster = 0, atlas_unmatched = 0, cubemap_unmatched = 0;
  for (auto [w, h] : sizes) {
    // Each supersampled cell of one family against the other family's cells at this size (the grid's
    // tessellations, box on and off, the refined series, the presets).
    for (int side = 0; side < 2; ++side) {
      for (const CsvRow& a : rows) {
        if (!is_render(a) || !at_size(a, w, h) || a.get_double("samples") <= 1) continue;
        const bool from_atlas = side == 0;
        if (from_atlas ? !(atlas_family(a) && a.get_double("max_direction_error") > 0) : !cubemap_family(a)) continue;
        const double pa = a.get_double("psnr_db");
        // The other mode's cheapest cell with this error or better (within kEqualErrorDb), and its
        // best error, for when none reaches it.
        const CsvRow* match = nullptr;
        const CsvRow* best = nullptr;
        for (const CsvRow& b : rows) {
          if (!is_render(b) || !at_size(b, w, h) || !(from_atlas ? cubemap_family(b) : atlas_family(b))) continue;
          const double pb = b.get_double("psnr_db");
          if (std::isnan(pb)) continue;
          if (!best || pb > best->get_double("psnr_db")) best = &b;
          if (pb >= pa - kEqualErrorDb && (!match || b.get_double("frame_ms") < match->get_double("frame_ms")))
            match = &b;
        }
        if (!best) continue;
        if (!header) {
          out << "## Refined, supersampled atlas-proj against cubemap-pixel at equal error\n\n"
              << "Each supersampled cell of one mode (atlas-proj with refinement; cubemap-pixel) against the other "
                 "mode's cheapest cell at the same size with its mirror PSNR or better (within "
              << fmt(kEqualErrorDb)
              << " dB), among every tessellation, box setting, refinement bound and preset this run measured; "
                 "where none reaches it, the other mode's best. The time split (CPU: cpu_uv; GL: draw and "
                 "readback) says why the faster one is.\n\n"
              << "| size | cell | dB | ms (cpu_uv + GL) | other mode's cheapest at this error | dB | ms (cpu_uv + GL) "
                 "| faster | why |\n|---|---|---|---|---|---|---|---|---|\n";
          header = true;
        }
        const CsvRow& b = match ? *match : *best;
        const double pb = b.get_double("psnr_db");
        const double ta = a.get_double("frame_ms"), tb = b.get_double("frame_ms");
        const CsvRow& atlas = from_atlas ? a : b;
        const CsvRow& cube = from_atlas ? b : a;
        std::string verdict, why;
        if (!match) {
          verdict = std::string(from_atlas ? "atlas-proj" : "cubemap-pixel") + ": no equal";
          why = std::string(from_atlas ? "cubemap-pixel" : "atlas-proj") + "'s best here is " + fmt(pb, "%.2f") +
                " dB: this error is out of its reach in this run";
          (from_atlas ? cubemap_unmatched : atlas_unmatched) += 1;
        } else {
          const bool atlas_wins = atlas.get_double("frame_ms") < cube.get_double("frame_ms");
          verdict = std::string(atlas_wins ? "atlas-proj" : "cubemap-pixel") + " " +
                    fmt(std::max(ta, tb) / std::min(ta, tb), "%.2f") + "x";
          (atlas_wins ? atlas_faster : cubemap_faster) += 1;
          if (atlas_wins)
            why = "cubemap-pixel needs " + cube.get("triangles") + " triangles at " + cube.get("samples") + "x" +
                  cube.get("samples") + " for it: GL " + fmt(gl_ms(cube)) + " ms against atlas-proj's " +
                  fmt(gl_ms(atlas)) + " GL + " + fmt(atlas.get_double("cpu_uv_ms")) + " CPU";
          else
            why = "atlas-proj's CPU part (UV generation" +
                  std::string(atlas.get_double("max_direction_error") > 0 ? ", refinement" : "") + ") is " +
                  fmt(atlas.get_double("cpu_uv_ms")) + " ms of its " + fmt(atlas.get_double("frame_ms")) +
                  "; cubemap-pixel's is GL alone (" + fmt(gl_ms(cube)) + " ms)";
        }
        auto time_text = [](const CsvRow& r) {
          return fmt(r.get_double("frame_ms")) + " (" + fmt(r.get_double("cpu_uv_ms")) + " + " + fmt(gl_ms(r)) + ")";
        };
        out << "| " << size_name(w, h) << " | " << cell_name(a) << " | " << fmt(pa, "%.2f") << " | " << time_text(a)
            << " | " << cell_name(b) << " | " << fmt(pb, "%.2f") << " | " << time_text(b) << " | " << verdict << " | "
            << why << " |\n";
      }
    }
  }
  if (!header) return;
  out << "\nOf the pairs: atlas-proj faster in " << atlas_faster << ", cubemap-pixel faster in " << cubemap_faster
      << "; an atlas-proj error no cubemap-pixel cell reached in " << cubemap_unmatched
      << ", a cubemap-pixel error no atlas-proj cell reached in " << atlas_unmatched
      << ". cubemap-pixel reflects per pixel off the mesh's flat facets with interpolated normals, so its error "
         "falls only with more triangles, which cost GL time; atlas-proj's falls with refinement, which costs "
         "CPU time (UV generation).\n\n";
}

}  // namespace envmap::bench
