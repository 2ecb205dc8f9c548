#include "bench_skips.h"

#include <functional>
#include <memory>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "bench_stats.h"
#include "geometry/raytracer.h"
#include "geometry/scene.h"
#include "geometry/uv_generator.h"
#include "gl/cube_faces.h"
#include "gl/renderer.h"

namespace envmap::bench {
namespace {

// Close to the sphere and looking past its side: about two thirds of it is outside the view.
Pose close_up(int size) {
  Pose p;
  p.eye = glm::vec3(0.3f, 0.4f, 1.6f);
  p.target = glm::vec3(0.6f, 0.1f, 0.0f);
  p.vfov_deg = 40.0f;
  p.width = p.height = size;
  return p;
}

Pose turned(const Pose& p, float deg) {
  Pose q = p;
  const glm::mat4 rot = glm::rotate(glm::mat4(1.0f), glm::radians(deg), glm::vec3(0, 1, 0));
  q.target = p.eye + glm::vec3(rot * glm::vec4(p.target - p.eye, 0.0f));
  return q;
}

struct Sample {
  double ms = 0, uv_ms = 0;
  UvStats stats;
};

// One skip: `measure(enabled, frame)` runs one timed unit; off and on alternate.
struct Skip {
  const char* name;
  std::string where;
  std::function<Result<Sample>(bool enabled, int frame)> measure;
};

Status run_one(const Skip& skip, const RunOptions& o, size_t triangles, int size, std::vector<CsvRow>& rows,
               std::ostream& log) {
  std::vector<double> ms[2], uv[2];
  UvStats stats[2];
  const int reps = std::max(5, o.grid.repetitions);
  for (int r = -o.grid.warmup; r < reps; ++r)
    for (int enabled = 0; enabled < 2; ++enabled) {
      Result<Sample> s = skip.measure(enabled != 0, r + o.grid.warmup);
      if (!s) return Error{std::string(skip.name) + ": " + s.error().message};
      if (r < 0) continue;
      ms[enabled].push_back(s->ms);
      uv[enabled].push_back(s->uv_ms);
      stats[enabled] = s->stats;
    }
  for (int enabled = 0; enabled < 2; ++enabled) {
    CsvRow row;
    row.set("kind", "skip").set("setting", o.grid.name).set_int("face_size", o.grid.face_size);
    row.set("skip", skip.name).set_int("enabled", enabled).set("mode", "atlas-proj");
    row.set_int("triangles", static_cast<long long>(triangles)).set_int("width", size).set_int("height", size);
    row.set_int("repetitions", reps).set("frame_ms", median(ms[enabled])).set("cpu_uv_ms", median(uv[enabled]));
    row.set_int("uv_triangles_out", static_cast<long long>(stats[enabled].triangles_out))
        .set_int("uv_clipped", static_cast<long long>(stats[enabled].clipped))
        .set_int("uv_culled",
                 static_cast<long long>(stats[enabled].culled) + static_cast<long long>(stats[enabled].outside_view));
    row.set("note", skip.where);
    rows.push_back(row);
  }
  log << "  skip " << skip.name << ": off " << median(ms[0]) << " ms, on " << median(ms[1]) << " ms\n";
  return ok_status();
}

}  // namespace

Status run_skips(const RunOptions& o, std::vector<CsvRow>& rows, std::ostream& log) {
  const GridSettings& g = o.grid;
  if (g.skip_triangles == 0) return ok_status();
  const Scene scene = make_default_scene(g.face_size);
  Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, g.skip_triangles);
  if (!mirror) return mirror.error();
  const size_t triangles = mirror->mesh.triangle_count();
  const int size = 512;
  // One renderer per state: each keeps its own UV buffer, so the off frames cannot hand a buffer to
  // the on frames (an unculled buffer serves a culled view, a buffer made for one eye the next frame).
  std::unique_ptr<gl::Renderer> renderers[2];
  const gl::Environment environment{render_cube_faces(scene, g.face_size), scene.room};
  gl::RendererOptions ropts;
  ropts.context.backend = o.backend;
  for (std::unique_ptr<gl::Renderer>& r : renderers) {
    Result<std::unique_ptr<gl::Renderer>> created = scene_renderer(ropts, environment, mirror.value());
    if (!created) return created.error();
    r = std::move(created.value());
  }

  Image frame_image;
  auto frame = [&](bool on, const Pose& pose, bool frustum_culling) -> Result<Sample> {
    gl::Renderer& renderer = *renderers[on ? 1 : 0];
    gl::FrameOptions f;
    f.mode = gl::RenderMode::AtlasProj;
    f.uv.cull_backfaces = o.cull_backfaces;
    f.frustum_culling = frustum_culling;
    const Clock::time_point t0 = Clock::now();
    if (Status s = renderer.render(pose, f, frame_image); !s) return s.error();
    return Sample{ms_between(t0, Clock::now()), renderer.last_timings().cpu_ms, renderer.uv_buffer().stats};
  };
  UvGenerator one_thread(1), all_threads(0);
  UvBuffer buffer;
  Result<MeshClusters> clusters = MeshClusters::build(mirror->mesh);
  if (!clusters) return clusters.error();
  auto generate = [&](UvGenerator& generator, const UvOptions& uv, int n) -> Result<Sample> {
    const Clock::time_point t0 = Clock::now();
    if (Status s = generator.generate(mirror->mesh, mirror->transform, jittered(Pose{}, n).eye, uv, buffer, {},
                                      &clusters.value());
        !s)
      return s.error();
    const double ms = ms_between(t0, Clock::now());
    return Sample{ms, ms, buffer.stats};
  };
  UvOptions base;
  base.layout = AtlasLayout{.face_size = g.face_size, .gutter = 2, .arrangement = AtlasArrangement::Grid3x2};
  base.cull_backfaces = o.cull_backfaces;

  const std::string threads = std::to_string(all_threads.threads()) + " threads";
  const std::vector<Skip> skips = {
      {"view-frustum culling", "close-up 512x512 frames, eye moving; most of the sphere off screen",
       [&](bool on, int n) { return frame(on, jittered(close_up(size), n), on); }},
      {"back-face culling", "UV generation alone, default pose",
       [&](bool on, int n) {
         UvOptions uv = base;
         uv.cull_backfaces = on;
         return generate(one_thread, uv, n);
       }},
      {"one-face fast path", "UV generation alone, default pose; off clips every triangle",
       [&](bool on, int n) {
         UvOptions uv = base;
         uv.fast_path = on;
         return generate(one_thread, uv, n);
       }},
      {"UV buffer reuse", "default-pose 512x512 frames: off moves the eye, on turns the view by 3 degrees",
       [&](bool on, int n) {
         Pose p;
         p.width = p.height = size;
         return on ? frame(on, turned(p, (n % 2) ? 3.0f : 0.0f), true) : frame(on, jittered(p, n), true);
       }},
      {"threads", "UV generation alone, default pose: 1 thread off, " + threads + " on",
       [&](bool on, int n) { return generate(on ? all_threads : one_thread, base, n); }},
  };
  log << "envmap-bench: skipped work, " << triangles << " triangles\n";
  for (const Skip& skip : skips)
    if (Status s = run_one(skip, o, triangles, size, rows, log); !s) return s;
  return ok_status();
}

}  // namespace envmap::bench
