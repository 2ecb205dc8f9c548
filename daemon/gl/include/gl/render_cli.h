// envmap-render's command: any mode, pose and size of the built-in scene to a PNG, rendered
// in-process, with its image error against the ray-traced references. envmap-render (daemon/tools)
// wires its options to RenderCommand and passes std::cout as the report stream; the library itself
// writes nothing to stdout.
//
// Two references, because a GL mode's error has two parts (docs/DESIGN.md §2): the real room traced
// from the true hit points (psnr_db: parallax included, what a viewer sees, the target of box
// projection) and the distant environment looked up from the capture centre (psnr_distant_db:
// the interpolation error alone, what UV refinement can reduce). Both are traced with the same
// reference_samples x reference_samples rays per pixel (raytracer.h), so that the reference's own
// aliasing of the walls' detail does not count against a mode that filters its texture.
#pragma once

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>

#include "common/result.h"
#include "geometry/scene.h"
#include "gl/context.h"
#include "io/environment_source.h"

namespace envmap::gl {

struct RenderCommand {
  std::string mode = "atlas-proj";  // a mode_name(), raytrace included
  std::string backend = "auto";     // context backend (context.h)
  Pose pose;                        // the scene's default view unless set
  bool box_projection = false;
  int face_size = 256;  // cube faces (and wall textures) of the built-in room
  int gutter = 2;
  size_t sphere_triangles = 4000;    // tessellation of the mirror sphere for the GL modes
  float max_direction_error = 0.0f;  // UvOptions::max_direction_error of the atlas modes (0 = off)
  std::string out_png;               // empty: no file
  std::string reference_png;         // empty: no file; else the ray-traced reference is written here
  bool compare = true;               // trace the reference and report PSNR / max abs error
  // Empty: the built-in room's procedural walls. Set: the user's six faces (io::load_environment)
  // become the room's wall textures, face F on wall F, which from the centre of the default cube room
  // is cube face F texel for texel (scene.h): the GL modes map the user's environment and the
  // reference traces the same one. face_size stays the size of the faces the GL path maps (resampled
  // from the user's when they differ); an equirectangular source with face_size 0 uses H/2.
  std::optional<io::EnvironmentSource> environment;
  // The renderer built with mip chains (RendererOptions::mipmaps: the atlas's gutter then widened to
  // gl::mipmapped_gutter) and the frame sampled trilinear (FrameOptions::mipmapped).
  bool mipmaps = false;
  // Rays per pixel along each axis of both references, in [1, kMaxSamplesPerAxis]; with mode
  // raytrace the written frame is this supersampled trace of the real room.
  int reference_samples = 1;
  // New fields go at the end, so that designated initialisers elsewhere keep compiling.
};

// Renders, writes the PNG(s), and writes a one-line report to `report`, the existing keys first (for
// the scripts and tests that parse them), then:
//   mode=atlas-proj box=0 size=512x512 backend=egl-surfaceless psnr_db=25.69 max_abs=173 pixels=12345
//     psnr_distant_db=31.20 max_abs_distant=120 ref_samples=1 frame_ms=41.37
// (one line). psnr_db, max_abs and pixels compare with the real room, psnr_distant_db and
// max_abs_distant with the distant environment; the error keys are left out with compare off, and
// ref_samples too when no reference was traced.
// frame_ms is the wall time (steady clock) of the one Renderer::render() call of a GL mode: the UV
// generation, draw and read-back of a first frame; for raytrace, the trace of the real room.
Status run_render_command(const RenderCommand& command, std::ostream& report);

}  // namespace envmap::gl
