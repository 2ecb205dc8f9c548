#include "bench_readback.h"

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "bench_measure.h"
#include "bench_report.h"
#include "bench_stats.h"
#include "geometry/scene.h"
#include "gl/renderer.h"

namespace envmap::bench {
namespace {

constexpr int kFaceSize = 256;

struct Way {
  std::string_view path;  // the CSV's path column
  gl::ReadbackMode mode;
  bool overlapped;
};
constexpr Way kWays[] = {{"direct", gl::ReadbackMode::Direct, false},
                         {"pixel-buffer", gl::ReadbackMode::PixelBuffer, false},
                         {"pixel-buffer-overlapped", gl::ReadbackMode::PixelBuffer, true}};

struct Samples {
  std::vector<double> period_ms;    // one finished frame to the next
  std::vector<double> readback_ms;  // the renderer's own (FrameTimings::readback_ms)
};

// `frames` frames after `warmup`, each eye moved (jittered), into `out`.
Status measure(gl::Renderer& r, const Way& way, const Pose& pose, int warmup, int frames, std::vector<uint8_t>& rgba,
               Samples& out) {
  gl::FrameOptions frame;  // atlas-proj
  int counter = 0;
  if (!way.overlapped) {
    for (int k = 0; k < warmup + frames; ++k) {
      const Clock::time_point t0 = Clock::now();
      if (Status s = r.render_into(jittered(pose, counter++), frame, rgba); !s) return s;
      if (k < warmup) continue;
      out.period_ms.push_back(ms_between(t0, Clock::now()));
      out.readback_ms.push_back(r.last_timings().readback_ms);
    }
    return ok_status();
  }
  Result<gl::Renderer::FrameTicket> in_readback = r.start_frame(jittered(pose, counter++), frame);
  if (!in_readback) return in_readback.error();
  Clock::time_point last = Clock::now();
  for (int k = 0; k < warmup + frames; ++k) {
    Result<gl::Renderer::FrameTicket> next = r.start_frame(jittered(pose, counter++), frame);
    if (!next) return next.error();
    if (Status s = r.finish_frame(in_readback.value(), rgba); !s) return s;
    const Clock::time_point now = Clock::now();
    if (k >= warmup) {
      out.period_ms.push_back(ms_between(last, now));
      out.readback_ms.push_back(r.last_timings().readback_ms);  // the finished frame's
    }
    last = now;
    in_readback = next;
  }
  return r.finish_frame(in_readback.value(), rgba);
}

}  // namespace

Status run_readback(const ReadbackOptions& options, std::vector<CsvRow>& rows, std::ostream& out, std::ostream& log) {
  if (options.repetitions < 1 || options.warmup < 0) return Error{"readback: repetitions must be at least 1"};
  const Scene scene = make_default_scene(kFaceSize);
  const gl::Environment environment{render_cube_faces(scene, kFaceSize), scene.room};
  Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, options.triangles);
  if (!mirror) return Error{"readback: " + mirror.error().message};
  std::vector<std::unique_ptr<gl::Renderer>> renderers;
  for (const Way& way : kWays) {
    gl::RendererOptions ro;
    ro.context.backend = options.backend;
    ro.readback = way.mode;
    Result<std::unique_ptr<gl::Renderer>> r = scene_renderer(ro, environment, mirror.value());
    if (!r) return Error{"readback: " + std::string(way.path) + ": " + r.error().message};
    renderers.push_back(std::move(r.value()));
  }
  const std::string backend(renderers.front()->context().backend_name());
  out << "## Readback (" << backend << ", atlas-proj, " << options.triangles << " triangles, moving eye; median frame "
      << "period of " << options.repetitions << " after " << options.warmup << " warm-up, the ways interleaved)\n\n"
      << "| resolution | way | frame ms | / direct | readback ms |\n|---|---|---:|---:|---:|\n";
  for (const auto& [width, height] : options.resolutions) {
    log << "envmap-bench: readback at " << width << "x" << height << "\n";
    Pose pose;
    pose.width = width;
    pose.height = height;
    std::vector<uint8_t> rgba(static_cast<size_t>(width) * static_cast<size_t>(height) * 4);
    // The ways take turns, a few frames each, so that a noisy neighbour spreads over all of them.
    std::vector<Samples> times(std::size(kWays));
    constexpr int kRounds = 3;
    for (int round = 0; round < kRounds; ++round)
      for (size_t w = 0; w < std::size(kWays); ++w) {
        const int frames = options.repetitions / kRounds + (round < options.repetitions % kRounds ? 1 : 0);
        if (frames == 0) continue;
        if (Status s = measure(*renderers[w], kWays[w], pose, options.warmup, frames, rgba, times[w]); !s)
          return Error{"readback: " + std::string(kWays[w].path) + ": " + s.error().message};
      }
    const double direct_ms = median(times[0].period_ms);
    for (size_t w = 0; w < std::size(kWays); ++w) {
      const double ms = median(times[w].period_ms);
      const double read_ms = median(times[w].readback_ms);
      rows.push_back(CsvRow()
                         .set("kind", "readback")
                         .set("setting", options.setting)
                         .set("backend", backend)
                         .set("mode", "atlas-proj")
                         .set("path", std::string(kWays[w].path))
                         .set_int("triangles", static_cast<long long>(options.triangles))
                         .set_int("width", width)
                         .set_int("height", height)
                         .set_int("repetitions", options.repetitions)
                         .set("frame_ms", ms)
                         .set("readback_ms", read_ms));
      out << "| " << width << "x" << height << " | " << kWays[w].path << " | " << fmt(ms, "%.2f") << " | "
          << fmt(ms / direct_ms, "%.2f") << " | " << fmt(read_ms, "%.2f") << " |\n";
    }
  }
  out << "\n";
  return ok_status();
}

}  // namespace envmap::bench
