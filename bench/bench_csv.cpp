#include "bench_csv.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>

namespace envmap::bench {

namespace {

constexpr std::array<std::string_view, 54> kColumns = {
    // what the row is
    "kind",       // render | uvgen | serve | refresh | skip | readback
    "skip",       // skip rows: which skipped work (bench_skips.h)
    "enabled",    // skip rows: 0 | 1, the skip off or on
    "setting",    // smoke | quick | full
    "backend",    // the GL context's backend (render rows of GL modes, serve rows)
    "mode",       // a render mode name, or atlas-proj-refined (bench_measure.h); serve rows: the daemon's mode
    "box",        // 0 | 1: box projection (parallax correction)
    "path",       // serve rows: in-process | daemon-inline | daemon-memfd; readback rows: bench_readback.h
    "format",     // serve rows: raw | png
    "triangles",  // the mirror mesh's triangles (raytrace: 0, the analytic sphere)
    "width",
    "height",
    "face_size",
    "repetitions",
    "max_direction_error",  // render rows of GL modes: UvOptions::max_direction_error, texels; 0 = off
    "quality",              // preset rows: fast | balanced | reference (gl::quality_knobs); empty elsewhere
    "samples",              // samples per pixel along each axis (FrameOptions / TraceOptions::samples_per_axis)
    // time, medians over the repetitions, milliseconds
    "frame_ms",      // render(): CPU work + GL draw + readback (raytrace: the trace)
    "cpu_uv_ms",     // UV generation (atlas modes), per-vertex reflections (cubemap-vertex), sphere map
    "draw_ms",       // GL submission to glFinish
    "readback_ms",   // glReadPixels and the row flip
    "encode_ms",     // encode_png of the frame, timed on its own
    "frame_png_ms",  // frame + encode, median of the per-frame sums
    // UV buffer (atlas modes)
    "uv_triangles_out",
    "uv_clipped",
    "uv_culled",
    // image error against the converged reference: the ray tracer at GridSettings::reference_samples
    // per axis (8 x 8 rays per pixel), tracing the real room (parallax included)
    "psnr_db",  // over the mirror object (eroded mask)
    "max_abs",
    "psnr_frame_db",    // over the whole frame: the room behind the mirror and its silhouette too
    "psnr_one_ray_db",  // over the mirror, against a one-ray-per-pixel trace (what aliasing agrees with)
    "psnr_distant_db",
    "max_abs_distant",  // converged reference with distant_environment: interpolation only
    "pixels",
    // direction error of the sampled direction vs the per-pixel reflection, texels of a face
    // over the output triangles that face the eye (DirectionErrorOptions::visible_only)
    "dir_kind",  // affine (atlas) | projective (atlas-proj, its refined series, cubemap-vertex)
    "dir_mean_texels",
    "dir_p95_texels",
    "dir_max_texels",
    // uvgen rows: UV generation alone
    "uv_threads_cpu_ratio",  // process CPU time / wall time while generating (cores in use)
    "uv_mtris_per_s",        // input triangles per second of wall time, millions
    "uv_mtris_per_core_s",   // input triangles per second of CPU time, millions
    // serve rows
    "rtt_ms",       // request sent to the whole reply (and, memfd, its pages) in hand
    "server_ms",    // the daemon's own timings: queue + uv + render + readback + encode
    "handover_ms",  // rtt - server: protocol, socket (or memfd) and client-side work
    "image_bytes",
    "client_map_ms",      // memfd rows: the client's mmap and page touching, part of handover_ms
    "client_release_ms",  // memfd rows: munmap and close once done (frees the pages), not in rtt_ms
    "uv_ms_server",
    "render_ms_server",
    "encode_ms_server",
    "rtt_p90_ms",
    // refresh rows: a dynamic environment's upload (bench_refresh.h), medians over the repetitions
    "refresh_call",  // set_environment (every face, whole) | update_faces (the changed ones)
    "faces_changed",
    "upload_ms",  // the call and a glFinish
    "note",
};

}  // namespace

std::span<const std::string_view> csv_columns() { return kColumns; }

CsvRow& CsvRow::set(std::string_view column, std::string value) {
  assert(std::find(kColumns.begin(), kColumns.end(), column) != kColumns.end());
  values_[std::string(column)] = std::move(value);
  return *this;
}

CsvRow& CsvRow::set(std::string_view column, double value) {
  if (std::isnan(value)) return set(column, std::string());
  if (std::isinf(value)) return set(column, std::string(value > 0 ? "inf" : ""));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return set(column, std::string(buf));
}

CsvRow& CsvRow::set_int(std::string_view column, long long value) { return set(column, std::to_string(value)); }

std::string CsvRow::get(std::string_view column) const {
  auto it = values_.find(column);
  return it == values_.end() ? std::string() : it->second;
}

double CsvRow::get_double(std::string_view column) const {
  const std::string s = get(column);
  if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
  if (s == "inf") return std::numeric_limits<double>::infinity();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || errno != 0) return std::numeric_limits<double>::quiet_NaN();
  return v;
}

Status write_csv(const std::string& path, const std::vector<CsvRow>& rows) {
  std::ofstream f(path, std::ios::trunc);
  if (!f) return Error{"cannot write " + path + ": " + std::strerror(errno)};
  for (size_t i = 0; i < kColumns.size(); ++i) f << (i ? "," : "") << kColumns[i];
  f << "\n";
  for (const CsvRow& row : rows) {
    for (size_t i = 0; i < kColumns.size(); ++i) {
      std::string v = row.get(kColumns[i]);
      if (v.find_first_of(",\"\n") != std::string::npos) {
        std::string q = "\"";
        for (char c : v) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
        v = q + "\"";
      }
      f << (i ? "," : "") << v;
    }
    f << "\n";
  }
  f.flush();
  if (!f) return Error{"writing " + path + " failed"};
  return ok_status();
}

}  // namespace envmap::bench
