#include "bench_refresh.h"

#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "bench_csv.h"
#include "bench_report.h"
#include "bench_stats.h"
#include "geometry/atlas_layout.h"
#include "geometry/cube_face.h"
#include "geometry/scene.h"
#include "gl/renderer.h"

namespace envmap::bench {
namespace {

struct Cell {
  const char* call;  // the CSV's refresh_call
  FaceMask changed;  // every face for the whole upload
};

// Noise: nothing a driver or a cache could shortcut.
gl::CubeFaces noise_faces(int n) {
  std::mt19937 rng(17);
  gl::CubeFaces faces;
  for (Image& img : faces) {
    img = Image(n, n);
    for (uint8_t& b : img.rgba) b = static_cast<uint8_t>(rng() & 0xff);
  }
  return faces;
}

// One timed call, with new content in the faces it uploads: the renderer does not compare faces, but
// an upload of identical bytes is not what a camera sends.
Result<double> time_call(gl::Renderer& renderer, gl::CubeFaces& faces, const Room& room, const Cell& cell, int round) {
  for (size_t i = 0; i < faces.size(); ++i)
    if (cell.changed.test(i)) faces[i].rgba[0] = static_cast<uint8_t>(round);
  const bool whole = std::string_view(cell.call) == "set_environment";
  const Clock::time_point start = Clock::now();
  Status s = whole ? renderer.set_environment({faces, room}) : renderer.update_environment_faces(faces, cell.changed);
  renderer.context().gl().Finish();  // the driver's copy counts too
  const double ms = ms_between(start, Clock::now());
  if (!s) return s.error();
  return ms;
}

Status check(const RefreshOptions& o) {
  if (o.face_sizes.empty()) return Error{"refresh: no face sizes"};
  for (int n : o.face_sizes)
    if (n < 1 || n > AtlasLayout::kMaxFaceSize)
      return Error{"refresh: face size " + std::to_string(n) + " outside [1, " +
                   std::to_string(AtlasLayout::kMaxFaceSize) + "]"};
  if (o.repetitions < 1 || o.repetitions > 1000) return Error{"refresh: repetitions must be in [1, 1000]"};
  if (o.warmup < 0 || o.warmup > 1000) return Error{"refresh: warm-up must be in [0, 1000]"};
  return ok_status();
}

}  // namespace

Status run_refresh(const RefreshOptions& options, const std::string& csv_path, std::ostream& out, std::ostream& log) {
  if (Status s = check(options); !s) return s;
  gl::RendererOptions ro;
  ro.context.backend = options.backend;
  Result<std::unique_ptr<gl::Renderer>> created = gl::Renderer::create(ro);
  if (!created) return Error{"refresh: " + created.error().message};
  gl::Renderer& renderer = *created.value();
  const std::string backend(renderer.context().backend_name());
  const Room room;  // the default room: the box changes nothing of the timing

  const FaceMask one = FaceMask().set(face_index(CubeFace::PosY));
  const FaceMask three = FaceMask(one).set(face_index(CubeFace::PosX)).set(face_index(CubeFace::PosZ));
  const Cell cells[] = {{"set_environment", FaceMask().set()},
                        {"update_faces", one},
                        {"update_faces", three},
                        {"update_faces", FaceMask().set()}};

  std::vector<CsvRow> rows;
  out << "## Environment refresh (" << backend << ", median of " << options.repetitions << " after " << options.warmup
      << " warm-up)\n\n| face size | call | faces | upload ms | / whole |\n|---:|---|---:|---:|---:|\n";
  int round = 0;
  for (int n : options.face_sizes) {
    log << "envmap-bench: refresh at " << n << "x" << n << " faces\n";
    gl::CubeFaces faces = noise_faces(n);
    // Every later call refreshes textures of this size, as a camera's would.
    if (Status s = renderer.set_environment({faces, room}); !s) return Error{"refresh: " + s.error().message};
    double whole_ms = kNaN;
    for (const Cell& cell : cells) {
      std::vector<double> times;
      for (int k = 0; k < options.warmup + options.repetitions; ++k) {
        Result<double> ms = time_call(renderer, faces, room, cell, ++round);
        if (!ms) return Error{"refresh: " + std::string(cell.call) + ": " + ms.error().message};
        if (k >= options.warmup) times.push_back(ms.value());
      }
      const double ms = median(times);
      if (std::string_view(cell.call) == "set_environment") whole_ms = ms;
      rows.push_back(CsvRow()
                         .set("kind", "refresh")
                         .set("setting", options.setting)
                         .set("backend", backend)
                         .set_int("face_size", n)
                         .set_int("repetitions", options.repetitions)
                         .set("refresh_call", cell.call)
                         .set_int("faces_changed", static_cast<long long>(cell.changed.count()))
                         .set("upload_ms", ms));
      out << "| " << n << " | " << cell.call << " | " << cell.changed.count() << " | " << fmt(ms, "%.2f") << " | "
          << fmt(ms / whole_ms, "%.2f") << " |\n";
    }
  }
  out << "\nrefresh CSV: " << csv_path << "\n";
  return write_csv(csv_path, rows);
}

}  // namespace envmap::bench
