#include "bench_measure.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <variant>

#include "bench_stats.h"
#include "daemon_client.h"
#include "envmapd/frame_image.h"
#include "geometry/direction_error.h"
#include "geometry/image.h"
#include "geometry/image_metrics.h"
#include "geometry/raytracer.h"
#include "geometry/scene.h"
#include "geometry/uv_generator.h"
#include "gl/cube_faces.h"
#include "gl/renderer.h"

namespace envmap::bench {

namespace {

BoxProjection room_box(const Room& room) { return BoxProjection{room.min, room.max, room.capture_centre}; }

void common_columns(CsvRow& row, const RunOptions& o, std::string_view kind) {
  row.set("kind", std::string(kind)).set("setting", o.grid.name).set_int("face_size", o.grid.face_size);
}

// The references of one size: the converged trace of the real room (the reference), the same with
// distant_environment, and the real room at one ray per pixel (what an aliased frame agrees with).
struct References {
  ReferenceImage real, distant, one_ray;
};

Result<ImageError> whole_frame_error(const Image& frame, const Image& reference) {
  Mask all(frame.width, frame.height);
  std::fill(all.bits.begin(), all.bits.end(), uint8_t{1});
  return compare_images(frame, reference, all);
}

void error_columns(CsvRow& row, const Image& frame, const References& refs) {
  if (Result<ImageError> e = compare_to_reference(frame, refs.real.image, refs.real.mask)) {
    row.set("psnr_db", e->psnr_db)
        .set_int("max_abs", e->max_abs_error)
        .set_int("pixels", static_cast<long long>(e->pixel_count));
  }
  if (Result<ImageError> e = whole_frame_error(frame, refs.real.image)) row.set("psnr_frame_db", e->psnr_db);
  if (Result<ImageError> e = compare_to_reference(frame, refs.one_ray.image, refs.one_ray.mask))
    row.set("psnr_one_ray_db", e->psnr_db);
  if (Result<ImageError> e = compare_to_reference(frame, refs.distant.image, refs.distant.mask)) {
    row.set("psnr_distant_db", e->psnr_db).set_int("max_abs_distant", e->max_abs_error);
  }
}

void direction_columns(CsvRow& row, std::string_view kind, const DirectionErrorStats& s) {
  row.set("dir_kind", std::string(kind))
      .set("dir_mean_texels", s.mean_texels)
      .set("dir_p95_texels", s.p95_texels)
      .set("dir_max_texels", s.max_texels);
}

Pose pose_at(const Resolution& res) {
  Pose pose;
  pose.width = res.width;
  pose.height = res.height;
  return pose;
}

}  // namespace

Result<std::unique_ptr<gl::Renderer>> scene_renderer(const gl::RendererOptions& options,
                                                     const gl::Environment& environment,
                                                     const gl::MirrorGeometry& mirror) {
  Result<std::unique_ptr<gl::Renderer>> r = gl::Renderer::create(options);
  if (!r) return r.error();
  if (Status s = r.value()->set_environment(environment); !s) return s.error();
  if (Status s = r.value()->set_mirror(mirror.mesh, mirror.transform); !s) return s.error();
  return r;
}

namespace {

std::optional<BoxProjection> box_for(const Scene& scene, bool box) {
  return box ? std::optional<BoxProjection>(room_box(scene.room)) : std::nullopt;
}

// Over the output triangles that face the eye: with culling off the back faces are in the buffer but
// no viewer sees them, so the culling-off and culling-on figures describe the same surface.
Result<DirectionError> visible_direction_error(const UvBuffer& buffer, const Pose& pose,
                                               const std::optional<BoxProjection>& box) {
  DirectionErrorOptions options;
  options.visible_only = true;
  Result<DirectionError> d = measure_direction_error(buffer, pose.eye, box, options);
  if (!d) return Error{"direction error: " + d.error().message};
  return d;
}

void uv_columns(CsvRow& row, const UvStats& st) {
  row.set_int("uv_triangles_out", static_cast<long long>(st.triangles_out))
      .set_int("uv_clipped", static_cast<long long>(st.clipped))
      .set_int("uv_culled", static_cast<long long>(st.culled));
}

// Cells measured side by side: warm-up frames, then rounds of one timed frame of each cell in turn
// (so that they share the machine's noise), every round's eye moved from the last one's (so atlas
// frames regenerate their UVs), then one frame of each at the exact pose for the error, after which
// `exact(i)` may look at the renderer (its UV buffer is cell i's exact pose's). Fills the time and
// image-error columns of rows[i] for frames[i].
Status measure_cells(gl::Renderer& renderer, const GridSettings& g, const Pose& pose,
                     const std::vector<gl::FrameOptions>& frames, const References& refs, std::vector<CsvRow>& rows,
                     const std::function<Status(size_t)>& exact = {}) {
  const size_t n = frames.size();
  Image image;
  for (int w = 0; w < g.warmup; ++w)
    for (const gl::FrameOptions& frame : frames)
      if (Status s = renderer.render(jittered(pose, w), frame, image); !s) return s;
  struct Samples {
    std::vector<double> total, cpu, draw, read, encode, with_png;
  };
  std::vector<Samples> samples(n);
  for (int r = 0; r < g.repetitions; ++r)
    for (size_t i = 0; i < n; ++i) {
      const Clock::time_point t0 = Clock::now();
      if (Status s = renderer.render(jittered(pose, g.warmup + r), frames[i], image); !s) return s;
      const double t = ms_between(t0, Clock::now());
      const gl::FrameTimings& ft = renderer.last_timings();
      const Clock::time_point e0 = Clock::now();
      Result<std::vector<uint8_t>> png = encode_png(image);
      const double e = ms_between(e0, Clock::now());
      if (!png) return png.error();
      Samples& c = samples[i];
      c.total.push_back(t);
      c.cpu.push_back(ft.cpu_ms);
      c.draw.push_back(ft.draw_ms);
      c.read.push_back(ft.readback_ms);
      c.encode.push_back(e);
      c.with_png.push_back(t + e);
    }
  for (size_t i = 0; i < n; ++i) {
    if (Status s = renderer.render(pose, frames[i], image); !s) return s;
    CsvRow& row = rows[i];
    const Samples& c = samples[i];
    row.set_int("width", pose.width).set_int("height", pose.height).set_int("repetitions", g.repetitions);
    row.set_int("samples", frames[i].samples_per_axis);
    row.set("frame_ms", median(c.total)).set("cpu_uv_ms", median(c.cpu)).set("draw_ms", median(c.draw));
    row.set("readback_ms", median(c.read)).set("encode_ms", median(c.encode)).set("frame_png_ms", median(c.with_png));
    error_columns(row, image, refs);
    if (exact)
      if (Status s = exact(i); !s) return s;
  }
  return ok_status();
}

Status measure_cell(gl::Renderer& renderer, const GridSettings& g, const Pose& pose, const gl::FrameOptions& frame,
                    const References& refs, CsvRow& row) {
  std::vector<CsvRow> one{row};
  if (Status s = measure_cells(renderer, g, pose, {frame}, refs, one); !s) return s;
  row = std::move(one.front());
  return ok_status();
}

}  // namespace

// ---- the preset series --------------------------------------------------------------------------------

namespace {

// Every GL mode x quality preset on the daemon's default sphere, at each preset size: fast and
// balanced interleaved frame by frame (the cost target's pair), reference after them (its 4 x 4
// target would displace balanced's 2 x 2 one every frame if it took turns with them).
Status run_preset_series(const RunOptions& o, gl::Renderer& renderer, const Scene& scene, const std::string& backend,
                         const std::function<const References&(const Resolution&)>& refs_at, std::vector<CsvRow>& rows,
                         std::ostream& log) {
  const GridSettings& g = o.grid;
  if (g.preset_resolutions.empty()) return ok_status();
  Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, g.preset_triangles);
  if (!mirror) return mirror.error();
  if (Status s = renderer.set_mirror(mirror->mesh, mirror->transform); !s) return s;
  const size_t triangles = mirror->mesh.triangle_count();
  const bool mipmaps = false;  // the bench's renderer is made without mip chains: no trilinear
  const std::vector<std::vector<gl::QualityPreset>> groups = {{gl::QualityPreset::Fast, gl::QualityPreset::Balanced},
                                                              {gl::QualityPreset::Reference}};
  for (const Resolution& res : g.preset_resolutions) {
    const Pose pose = pose_at(res);
    for (gl::RenderMode mode : gl::kAllRenderModes) {
      if (mode == gl::RenderMode::Raytrace) continue;
      for (const std::vector<gl::QualityPreset>& group : groups) {
        std::vector<gl::FrameOptions> frames;
        std::vector<CsvRow> cells;
        for (gl::QualityPreset preset : group) {
          gl::FrameOptions frame = preset_frame(mode, preset, mipmaps);
          frame.uv.cull_backfaces = o.cull_backfaces;
          CsvRow row;
          common_columns(row, o, "render");
          row.set("backend", backend).set("mode", std::string(gl::mode_name(mode)));
          row.set("quality", std::string(gl::quality_preset_name(preset))).set_int("box", frame.box_projection ? 1 : 0);
          row.set_int("triangles", static_cast<long long>(triangles))
              .set("max_direction_error", static_cast<double>(frame.uv.max_direction_error));
          frames.push_back(frame);
          cells.push_back(row);
        }
        auto direction = [&](size_t i) -> Status {
          // Only the UV-buffer modes: the renderer's buffer is theirs (cubemap-vertex's figure, the
          // unrefined projective one, is in the grid's rows).
          if (!gl::mode_uses_uv_buffer(mode)) return ok_status();
          Result<DirectionError> d =
              visible_direction_error(renderer.uv_buffer(), pose, box_for(scene, frames[i].box_projection));
          if (!d) return d.error();
          uv_columns(cells[i], renderer.uv_buffer().stats);
          if (mode == gl::RenderMode::Atlas)
            direction_columns(cells[i], "affine", d->affine);
          else
            direction_columns(cells[i], "projective", d->projective);
          return ok_status();
        };
        if (Status s = measure_cells(renderer, g, pose, frames, refs_at(res), cells, direction); !s) return s;
        for (CsvRow& row : cells) {
          log << "  preset " << row.get("quality") << " " << row.get("mode") << " " << res.width << "x" << res.height
              << ": " << row.get("frame_ms") << " ms, " << row.get("psnr_db") << " dB mirror, "
              << row.get("psnr_frame_db") << " dB frame\n";
          rows.push_back(std::move(row));
        }
      }
    }
  }
  return ok_status();
}

}  // namespace

// ---- render grid ------------------------------------------------------------------------------------

Status run_render_grid(const RunOptions& o, std::vector<CsvRow>& rows, std::ostream& log, std::string& gl_renderer) {
  const GridSettings& g = o.grid;
  const Scene scene = make_default_scene(g.face_size);
  gl::RendererOptions ropts;
  ropts.context.backend = o.backend;
  Result<std::unique_ptr<gl::Renderer>> created = gl::Renderer::create(ropts);
  if (!created) return created.error();
  gl::Renderer& renderer = *created.value();
  const std::string backend(renderer.context().backend_name());
  gl_renderer = renderer.context().describe();
  log << "envmap-bench: " << gl_renderer << "\n";
  if (Status s = renderer.set_environment({render_cube_faces(scene, g.face_size), scene.room}); !s) return s;

  Result<RayTracer> tracer = RayTracer::create(scene);
  if (!tracer) return tracer.error();

  // The references, traced once per size (the grid's and the preset series'), and the ray tracer's
  // own time at one ray and at the reference's rays per pixel.
  std::vector<Resolution> sizes = g.resolutions;
  for (const Resolution& res : g.preset_resolutions)
    if (std::none_of(sizes.begin(), sizes.end(),
                     [&](const Resolution& r) { return r.width == res.width && r.height == res.height; }))
      sizes.push_back(res);
  std::map<std::pair<int, int>, References> refs;
  for (const Resolution& res : sizes) {
    const Pose pose = pose_at(res);
    TraceOptions converged;
    converged.samples_per_axis = g.reference_samples;
    const Clock::time_point c0 = Clock::now();
    Result<ReferenceImage> real = tracer->render(pose, converged);
    const double converged_ms = ms_between(c0, Clock::now());
    if (!real) return real.error();
    TraceOptions distant_options = converged;
    distant_options.distant_environment = true;
    Result<ReferenceImage> distant = tracer->render(pose, distant_options);
    if (!distant) return distant.error();
    std::vector<double> times;
    std::optional<ReferenceImage> one_ray;
    for (int r = 0; r < std::max(1, g.raytrace_repetitions); ++r) {
      const Clock::time_point t0 = Clock::now();
      Result<ReferenceImage> img = tracer->render(pose);
      times.push_back(ms_between(t0, Clock::now()));
      if (!img) return img.error();
      one_ray = std::move(img.value());
    }
    References& ref = refs[{res.width, res.height}];
    ref = {std::move(real.value()), std::move(distant.value()), std::move(*one_ray)};
    // The one-ray trace against the reference is how far aliasing alone takes a per-pixel exact
    // renderer; the reference against its distant twin is the parallax the cube map cannot represent.
    for (int samples : {1, g.reference_samples}) {
      const bool reference = samples == g.reference_samples;
      const ReferenceImage& image = reference ? ref.real : ref.one_ray;
      CsvRow row;
      common_columns(row, o, "render");
      row.set("backend", "cpu").set("mode", "raytrace").set_int("box", 0).set_int("triangles", 0);
      row.set_int("width", res.width).set_int("height", res.height).set_int("samples", samples);
      row.set_int("repetitions", reference ? 1 : static_cast<long long>(times.size()));
      row.set("frame_ms", reference ? converged_ms : median(times));
      if (!reference) {
        if (Result<ImageError> e = compare_to_reference(image.image, ref.real.image, ref.real.mask))
          row.set("psnr_db", e->psnr_db).set_int("max_abs", e->max_abs_error);
        if (Result<ImageError> e = whole_frame_error(image.image, ref.real.image)) row.set("psnr_frame_db", e->psnr_db);
      }
      if (Result<ImageError> e = compare_to_reference(image.image, ref.distant.image, ref.distant.mask))
        row.set("psnr_distant_db", e->psnr_db)
            .set_int("max_abs_distant", e->max_abs_error)
            .set_int("pixels", static_cast<long long>(e->pixel_count));
      row.set("note", reference ? "the reference; psnr_distant = parallax alone" : "one ray per pixel");
      const Clock::time_point e0 = Clock::now();
      if (Result<std::vector<uint8_t>> png = encode_png(image.image))
        row.set("encode_ms", ms_between(e0, Clock::now()));
      rows.push_back(row);
      if (samples == g.reference_samples) break;  // a reference of one ray: one row
    }
    log << "  raytrace " << res.width << "x" << res.height << ": " << median(times) << " ms, " << g.reference_samples
        << "x" << g.reference_samples << " reference " << converged_ms << " ms\n";
  }
  auto refs_at = [&](const Resolution& res) -> const References& { return refs.at({res.width, res.height}); };

  const std::vector<ModeVariant> variants = mode_variants();
  for (size_t requested : g.triangles) {
    Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, requested);
    if (!mirror) return mirror.error();
    if (Status s = renderer.set_mirror(mirror->mesh, mirror->transform); !s) return s;
    const size_t triangles = mirror->mesh.triangle_count();
    // Direction error depends on the mesh, the eye and box projection, not on the resolution: measured
    // once per box setting on the first atlas frame's buffer (atlas and atlas-proj share one buffer).
    std::map<bool, DirectionError> direction;
    std::map<bool, UvStats> uv_stats;

    for (size_t ri = 0; ri < g.resolutions.size(); ++ri) {
      const Resolution& res = g.resolutions[ri];
      const Pose pose = pose_at(res);
      for (const ModeVariant& v : variants) {
        if (v.mode == gl::RenderMode::Raytrace) continue;
        gl::FrameOptions frame;
        frame.mode = v.mode;
        frame.box_projection = v.box;
        frame.uv.cull_backfaces = o.cull_backfaces;
        CsvRow row;
        common_columns(row, o, "render");
        row.set("backend", backend).set("mode", std::string(gl::mode_name(v.mode))).set_int("box", v.box ? 1 : 0);
        row.set_int("triangles", static_cast<long long>(triangles)).set("max_direction_error", 0.0);
        if (Status s = measure_cell(renderer, g, pose, frame, refs_at(res), row); !s) return s;

        const bool atlas_family = v.mode == gl::RenderMode::Atlas || v.mode == gl::RenderMode::AtlasProj;
        if (atlas_family && !direction.count(v.box)) {
          Result<DirectionError> d = visible_direction_error(renderer.uv_buffer(), pose, box_for(scene, v.box));
          if (!d) return d.error();
          direction[v.box] = d.value();
          uv_stats[v.box] = renderer.uv_buffer().stats;
        }
        if (atlas_family) uv_columns(row, uv_stats[v.box]);
        // cubemap-vertex interpolates the same per-vertex reflections linearly and projects per pixel:
        // the projective UVs' direction (docs/DESIGN.md §2), so it shares atlas-proj's figure.
        if (auto it = direction.find(v.box); it != direction.end()) {
          if (v.mode == gl::RenderMode::Atlas) direction_columns(row, "affine", it->second.affine);
          if (v.mode == gl::RenderMode::AtlasProj || v.mode == gl::RenderMode::CubemapVertex)
            direction_columns(row, "projective", it->second.projective);
        }
        rows.push_back(row);
        log << "  " << gl::mode_name(v.mode) << (v.box ? " box" : "") << " " << triangles << " tris " << res.width
            << "x" << res.height << ": " << row.get("frame_ms") << " ms, " << row.get("psnr_db") << " dB\n";
      }
    }
  }

  // The refined series: atlas-proj with error-bounded refinement on the coarse meshes, each bound.
  for (size_t requested : g.refine_triangles) {
    Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, requested);
    if (!mirror) return mirror.error();
    if (Status s = renderer.set_mirror(mirror->mesh, mirror->transform); !s) return s;
    const size_t triangles = mirror->mesh.triangle_count();
    // The refined buffer, like the plain one, does not depend on the resolution: one measurement per
    // box setting and bound.
    std::map<std::pair<bool, float>, std::pair<DirectionError, UvStats>> measured;
    for (size_t ri = 0; ri < g.resolutions.size(); ++ri) {
      const Resolution& res = g.resolutions[ri];
      const Pose pose = pose_at(res);
      for (bool box : {false, true})
        for (float bound : g.refine_bounds) {
          gl::FrameOptions frame;
          frame.mode = gl::RenderMode::AtlasProj;
          frame.box_projection = box;
          frame.uv.cull_backfaces = o.cull_backfaces;
          frame.uv.max_direction_error = bound;
          CsvRow row;
          common_columns(row, o, "render");
          row.set("backend", backend).set("mode", std::string(kRefinedSeries)).set_int("box", box ? 1 : 0);
          row.set_int("triangles", static_cast<long long>(triangles))
              .set("max_direction_error", static_cast<double>(bound));
          if (Status s = measure_cell(renderer, g, pose, frame, refs_at(res), row); !s) return s;
          const std::pair key{box, bound};
          if (!measured.count(key)) {
            Result<DirectionError> d = visible_direction_error(renderer.uv_buffer(), pose, box_for(scene, box));
            if (!d) return d.error();
            measured[key] = {d.value(), renderer.uv_buffer().stats};
          }
          uv_columns(row, measured[key].second);
          direction_columns(row, "projective", measured[key].first.projective);
          rows.push_back(row);
          log << "  " << kRefinedSeries << (box ? " box" : "") << " T=" << bound << " " << triangles << " tris "
              << res.width << "x" << res.height << ": " << row.get("frame_ms") << " ms, " << row.get("psnr_db")
              << " dB, " << row.get("uv_triangles_out") << " drawn\n";
        }
    }
  }
  return run_preset_series(o, renderer, scene, backend, refs_at, rows, log);
}

// ---- UV generation throughput -------------------------------------------------------------------------

Status run_uvgen(const RunOptions& o, std::vector<CsvRow>& rows, std::ostream& log) {
  const GridSettings& g = o.grid;
  if (g.uvgen_triangles == 0) return ok_status();
  const Scene scene = make_default_scene(1);
  Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, g.uvgen_triangles);
  if (!mirror) return mirror.error();
  const size_t triangles = mirror->mesh.triangle_count();
  // Built once per mesh, as the daemon and the renderer do at scene selection.
  Result<MeshClusters> clusters = MeshClusters::build(mirror->mesh);
  if (!clusters) return clusters.error();
  // One thread (the per-core figure of target 3), then one per hardware thread (the renderer's
  // default): the same buffer, so the CPU time per triangle should hardly move.
  for (unsigned threads : {1u, 0u})
    for (bool box : {false, true}) {
      UvOptions uv;
      uv.layout = AtlasLayout{.face_size = g.face_size, .gutter = 2, .arrangement = AtlasArrangement::Grid3x2};
      uv.cull_backfaces = o.cull_backfaces;
      if (box) uv.box_projection = room_box(scene.room);
      UvGenerator generator(threads);
      UvBuffer buffer;
      const Pose pose;
      int counter = 0;
      for (int w = 0; w < g.warmup; ++w)
        if (Status s = generator.generate(mirror->mesh, mirror->transform, jittered(pose, counter++).eye, uv, buffer,
                                          {}, &clusters.value());
            !s)
          return s;
      std::vector<double> wall, cpu;
      for (int r = 0; r < std::max(9, g.repetitions); ++r) {
        const double c0 = process_cpu_ms();
        const Clock::time_point t0 = Clock::now();
        if (Status s = generator.generate(mirror->mesh, mirror->transform, jittered(pose, counter++).eye, uv, buffer,
                                          {}, &clusters.value());
            !s)
          return s;
        wall.push_back(ms_between(t0, Clock::now()));
        cpu.push_back(process_cpu_ms() - c0);
      }
      const double w = median(wall), c = median(cpu);
      CsvRow row;
      common_columns(row, o, "uvgen");
      row.set("mode", "atlas-proj").set_int("box", box ? 1 : 0).set_int("triangles", static_cast<long long>(triangles));
      row.set_int("repetitions", static_cast<long long>(wall.size())).set("cpu_uv_ms", w);
      row.set("uv_threads_cpu_ratio", c / w).set("uv_mtris_per_s", static_cast<double>(triangles) / (w * 1e3));
      row.set("uv_mtris_per_core_s", static_cast<double>(triangles) / (c * 1e3));
      row.set_int("uv_triangles_out", static_cast<long long>(buffer.stats.triangles_out))
          .set_int("uv_clipped", static_cast<long long>(buffer.stats.clipped))
          .set_int("uv_culled", static_cast<long long>(buffer.stats.culled));
      row.set("note", std::string(o.cull_backfaces ? "culling on" : "culling off") + ", " +
                          std::to_string(generator.threads()) + (generator.threads() == 1 ? " thread" : " threads"));
      rows.push_back(row);
      log << "  uvgen " << triangles << " tris box=" << box << " threads=" << generator.threads() << ": " << w
          << " ms wall, " << c << " ms cpu\n";
    }
  return ok_status();
}

// ---- serving through the daemon ---------------------------------------------------------------------

namespace {

struct ServeSample {
  double rtt_ms = 0, server_ms = 0, uv_ms = 0, render_ms = 0, encode_ms = 0, client_ms = 0, release_ms = 0;
  uint64_t bytes = 0;
};

// A delivered memfd frame in the client's hands, taken as libenvmapd-client takes it (the seals and
// size checked, the file mapped whole when the daemon padded it, the fd closed), then every page
// touched. Releasing it (the unmap: the last reference frees the pages) is the client's business once
// it is done with the frame, as freeing an inline reply's buffer is, so it is timed apart from the
// handover.
class TakenFrame {
 public:
  Status take(int fd, uint64_t size) {
    envmapd::Expected<envmapd::FrameImage> image = envmapd::FrameImage::map_sealed_memfd(fd, size);
    if (!image) return Error{image.error().message};
    image_ = std::move(image.value());
    volatile uint8_t sink = 0;
    const std::span<const uint8_t> bytes = image_.bytes();
    for (size_t i = 0; i < bytes.size(); i += 4096) sink = static_cast<uint8_t>(sink + bytes[i]);
    (void)sink;
    return ok_status();
  }
  void release() { image_ = envmapd::FrameImage{}; }

 private:
  envmapd::FrameImage image_;
};

// From version 2 a memfd frame stays in flight (counted against max_memfd_frames, SPEC.md §6.1) until
// the client sends release_frame; one that never does stalls its own renders after four frames.
Status release_memfd_frame(DaemonConnection& c, uint64_t sequence) {
  Result<ReceivedReply> r = c.call(protocol::ReleaseFrame{sequence});
  if (!r) return r.error();
  if (r->fd >= 0) ::close(r->fd);
  if (!std::holds_alternative<protocol::Ack>(r->reply)) return Error{"envmapd did not acknowledge release_frame"};
  return ok_status();
}

Result<ServeSample> serve_once(DaemonConnection& c, const protocol::Render& request, uint32_t version) {
  const Clock::time_point t0 = Clock::now();
  Result<ReceivedReply> r = c.call(request);
  if (!r) return r.error();
  const int fd = r->fd;
  const auto* frame = std::get_if<protocol::RenderedFrame>(&r->reply);
  if (!frame) {
    if (fd >= 0) ::close(fd);
    if (const auto* e = std::get_if<protocol::ErrorReply>(&r->reply)) return Error{"envmapd: " + e->message};
    return Error{"envmapd answered render with something else"};
  }
  double client_ms = 0;
  TakenFrame taken;
  if (request.delivery == protocol::Delivery::Memfd) {
    if (fd < 0) return Error{"memfd frame without a descriptor"};
    const Clock::time_point m0 = Clock::now();
    Status s = taken.take(fd, frame->memfd_size);
    client_ms = ms_between(m0, Clock::now());
    if (!s) return s.error();
  } else if (fd >= 0) {
    ::close(fd);
  }
  ServeSample out;
  out.rtt_ms = ms_between(t0, Clock::now());
  out.client_ms = client_ms;
  const Clock::time_point r0 = Clock::now();
  taken.release();
  out.release_ms = ms_between(r0, Clock::now());
  // Telling the daemon is the protocol's part of the release, outside both timings.
  if (request.delivery == protocol::Delivery::Memfd && version >= 2)
    if (Status s = release_memfd_frame(c, frame->sequence); !s) return s.error();
  const protocol::FrameTiming& t = frame->timing;
  out.server_ms = static_cast<double>(t.queue_ns + t.uv_ns + t.render_ns + t.readback_ns + t.encode_ns) * 1e-6;
  out.uv_ms = static_cast<double>(t.uv_ns) * 1e-6;
  out.render_ms = static_cast<double>(t.render_ns + t.readback_ns) * 1e-6;
  out.encode_ms = static_cast<double>(t.encode_ns) * 1e-6;
  out.bytes = frame->image_size();
  return out;
}

// `version` is the one hello chose: from version 3 a render carries its quality (SPEC.md §5.6), here
// the defaults (the daemon's filter, no override of the preset's refinement); from version 4 it names
// its preset, `preset` (the in-process twin renders the same one).
protocol::Render render_request(const Pose& pose, protocol::Delivery delivery, uint32_t version,
                                protocol::QualityPreset preset) {
  protocol::Render m;
  m.eye = {pose.eye.x, pose.eye.y, pose.eye.z};
  m.target = {pose.target.x, pose.target.y, pose.target.z};
  m.up = {pose.up.x, pose.up.y, pose.up.z};
  m.vertical_fov_deg = pose.vfov_deg;
  m.width = static_cast<uint32_t>(pose.width);
  m.height = static_cast<uint32_t>(pose.height);
  m.mode = protocol::RenderMode::AtlasProj;
  m.box_projection = false;
  m.format = protocol::ImageFormat::RawRgba8;
  m.delivery = delivery;
  if (version >= 3) m.quality = protocol::RenderQuality{};
  if (version >= 4) m.preset_quality = protocol::RenderPresetQuality{.preset = preset};
  return m;
}

double p90(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::ceil(0.9 * static_cast<double>(v.size()))) - 1];
}

}  // namespace

Status run_serve(const RunOptions& o, std::vector<CsvRow>& rows, std::ostream& log) {
  const GridSettings& g = o.grid;
  if (!g.daemon) return ok_status();
  DaemonOptions dopts;
  dopts.binary = o.envmapd_binary;
  dopts.backend = o.daemon_backend;
  dopts.face_size = g.face_size;
  dopts.sphere_triangles = g.daemon_triangles;
  Result<DaemonProcess> daemon = DaemonProcess::start(dopts);
  if (!daemon) return daemon.error();
  Result<DaemonConnection> conn = DaemonConnection::connect(daemon->socket_path());
  if (!conn) return conn.error();
  uint32_t version = 0;
  {
    protocol::Hello hello;
    hello.client_name = "envmap-bench";
    Result<ReceivedReply> r = conn->call(hello);
    if (!r) return r.error();
    const auto* h = std::get_if<protocol::HelloReply>(&r->reply);
    if (!h) return Error{"envmapd refused hello"};
    version = h->version;
    log << "envmap-bench: daemon " << h->server_description << "\n";
  }

  // The in-process twin: the daemon's scene (the default room, the same sphere) and its frame options.
  const Scene scene = make_default_scene(g.face_size);
  Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, g.daemon_triangles);
  if (!mirror) return mirror.error();
  gl::RendererOptions twin;
  twin.context.backend = o.daemon_backend;
  Result<std::unique_ptr<gl::Renderer>> created =
      scene_renderer(twin, {render_cube_faces(scene, g.face_size), scene.room}, mirror.value());
  if (!created) return created.error();
  gl::Renderer& renderer = *created.value();
  const std::string backend(renderer.context().backend_name());

  // The daemon's default preset, balanced, named in each request (a daemon before version 4 knows no
  // presets: its default frame is fast's); the twin renders the same frame (preset_frame: the
  // daemon, like the twin, has no mip chains by default).
  const bool balanced = version >= 4;
  const gl::QualityPreset preset = balanced ? gl::QualityPreset::Balanced : gl::QualityPreset::Fast;
  const protocol::QualityPreset wire_preset =
      balanced ? protocol::QualityPreset::Balanced : protocol::QualityPreset::Fast;
  const gl::FrameOptions frame = preset_frame(gl::RenderMode::AtlasProj, preset, false);
  const std::string preset_name(gl::quality_preset_name(preset));
  const Resolution sizes[] = {{512, 512}, {1920, 1080}};
  for (const Resolution& res : sizes) {
    const Pose pose = pose_at(res);
    Image image;
    std::vector<double> inproc;
    std::map<protocol::Delivery, std::vector<ServeSample>> samples;
    const protocol::Delivery deliveries[] = {protocol::Delivery::Inline, protocol::Delivery::Memfd};
    int counter = 0;
    // Warm-up, then the three paths interleaved frame by frame so that they share the machine's noise.
    for (int r = -2; r < g.daemon_repetitions; ++r) {
      // A new eye every frame: the daemon's UV cache holds several buffers, so alternating two eyes
      // would let it skip the UV generation that the in-process twin does.
      Pose p = pose;
      p.eye.x += kEyeJitter * 0.1f * static_cast<float>(counter++);
      const Clock::time_point t0 = Clock::now();
      if (Status s = renderer.render(p, frame, image); !s) return s;
      const double t = ms_between(t0, Clock::now());
      if (r >= 0) inproc.push_back(t);
      for (protocol::Delivery d : deliveries) {
        Result<ServeSample> s = serve_once(conn.value(), render_request(p, d, version, wire_preset), version);
        if (!s) return s.error();
        if (r >= 0) samples[d].push_back(s.value());
      }
    }
    const double inproc_ms = median(inproc);
    {
      CsvRow row;
      common_columns(row, o, "serve");
      row.set("backend", backend)
          .set("mode", "atlas-proj")
          .set("quality", preset_name)
          .set_int("box", frame.box_projection ? 1 : 0)
          .set("path", "in-process")
          .set("format", "raw");
      row.set_int("triangles", static_cast<long long>(mirror->mesh.triangle_count()));
      row.set_int("width", res.width)
          .set_int("height", res.height)
          .set_int("repetitions", static_cast<long long>(inproc.size()));
      row.set("frame_ms", inproc_ms).set("rtt_ms", inproc_ms).set("rtt_p90_ms", p90(inproc));
      row.set_int("image_bytes", static_cast<long long>(image.rgba.size()));
      rows.push_back(row);
    }
    for (protocol::Delivery d : deliveries) {
      const std::vector<ServeSample>& v = samples[d];
      std::vector<double> rtt, server, handover, uv, render, encode, client, release;
      for (const ServeSample& s : v) {
        rtt.push_back(s.rtt_ms);
        server.push_back(s.server_ms);
        handover.push_back(s.rtt_ms - s.server_ms);
        uv.push_back(s.uv_ms);
        render.push_back(s.render_ms);
        encode.push_back(s.encode_ms);
        client.push_back(s.client_ms);
        release.push_back(s.release_ms);
      }
      CsvRow row;
      common_columns(row, o, "serve");
      row.set("backend", o.daemon_backend)
          .set("mode", "atlas-proj")
          .set("quality", preset_name)
          .set_int("box", frame.box_projection ? 1 : 0);
      row.set("path", d == protocol::Delivery::Inline ? "daemon-inline" : "daemon-memfd").set("format", "raw");
      row.set_int("triangles", static_cast<long long>(mirror->mesh.triangle_count()));
      row.set_int("width", res.width)
          .set_int("height", res.height)
          .set_int("repetitions", static_cast<long long>(v.size()));
      row.set("rtt_ms", median(rtt))
          .set("rtt_p90_ms", p90(rtt))
          .set("server_ms", median(server))
          .set("handover_ms", median(handover));
      if (d == protocol::Delivery::Memfd)
        row.set("client_map_ms", median(client)).set("client_release_ms", median(release));
      row.set("uv_ms_server", median(uv))
          .set("render_ms_server", median(render))
          .set("encode_ms_server", median(encode));
      row.set_int("image_bytes", v.empty() ? 0 : static_cast<long long>(v.front().bytes));
      row.set("note", d == protocol::Delivery::Memfd ? "client maps the memfd and touches every page" : "");
      rows.push_back(row);
      log << "  serve " << res.width << "x" << res.height << " " << row.get("path") << ": rtt " << median(rtt)
          << " ms (in-process " << inproc_ms << " ms), handover " << median(handover) << " ms\n";
    }
  }
  daemon->stop();
  return ok_status();
}

}  // namespace envmap::bench
