// The benchmark grid of envmap-bench: which tessellations, resolutions, modes, box-projection
// settings and quality presets are measured, against which reference, and how often, for each named
// setting (smoke, quick, full).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "gl/quality_preset.h"
#include "gl/render_mode.h"
#include "gl/renderer.h"

namespace envmap::bench {

struct Resolution {
  int width = 0;
  int height = 0;
};

struct GridSettings {
  std::string name;               // "smoke", "quick", "full"
  std::vector<size_t> triangles;  // sphere tessellations requested (make_uv_sphere_with_triangles)
  std::vector<Resolution> resolutions;
  int warmup = 1;                    // frames rendered and discarded before the timed ones
  int repetitions = 5;               // timed frames per cell; the median is reported
  int raytrace_repetitions = 3;      // the CPU reference is slow at large sizes
  int face_size = 256;               // cube faces (and wall textures) of the built-in room
  size_t uvgen_triangles = 1000000;  // the UV-generation throughput measurement (target 3); 0: skip
  size_t skip_triangles = 200000;    // the skipped-work measurements (bench_skips.h); 0: skip
  bool daemon = true;                // the serving measurements (targets 4, 5)
  size_t daemon_triangles = 10000;   // tessellation of the daemon's (and its in-process twin's) sphere
  int daemon_repetitions = 15;
  // The refined series (atlas-proj with UvOptions::max_direction_error): these tessellations, each
  // bound (texels of a face), box off and on, at every resolution. Its own list, not --triangles': the
  // refinement is what makes a coarse mesh good, and on a fine one it has nothing left to split.
  std::vector<size_t> refine_triangles;
  std::vector<float> refine_bounds;
  // The reference every image error is measured against: the ray tracer at this many rays per pixel
  // along each axis (TraceOptions::samples_per_axis), traced once per size. 8 x 8 is converged
  // (envmap-render's kConvergedReferenceSamples: 4 x 4 and 8 x 8 give every mode's PSNR within
  // 0.3 dB); smoke takes 4 x 4 to stay within seconds under the sanitizers.
  int reference_samples = 8;
  // The preset series: every GL mode x quality preset (gl::quality_knobs) on the daemon's default
  // sphere (SceneConfig::sphere_triangles) at these sizes; fast and balanced interleaved frame by
  // frame, so that the cost target (balanced / fast) compares frames that shared the machine.
  std::vector<Resolution> preset_resolutions;
  size_t preset_triangles = 4000;
};

// smoke: a few seconds, for the CTest; quick: about a minute (CI); full: the figures of docs/benchmarks.md.
Result<GridSettings> grid_settings(std::string_view name);

// One cell of the render grid: a GL mode (or raytrace) with or without box projection.
struct ModeVariant {
  gl::RenderMode mode;
  bool box = false;
};
// Every mode, box projection off and on where the mode supports it (raytrace: once; it traces the
// real room, so box projection does not apply).
std::vector<ModeVariant> mode_variants();

// The frame a quality preset gives `mode` in the built-in room, as envmapd resolves it
// (server/render_quality.cpp): the preset's samples per axis; its refinement bound in the modes that
// draw a UV buffer; box projection where the mode has it, the built-in room's environment being
// captured in that room; trilinear sampling only when the renderer has mip chains (`mipmaps`).
gl::FrameOptions preset_frame(gl::RenderMode mode, gl::QualityPreset preset, bool mipmaps);

}  // namespace envmap::bench
