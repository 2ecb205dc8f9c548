// The render command of the tools (until the daemon exists): any mode, pose and size of the built-in
// scene to a PNG, with its image error against the ray-traced reference. The lead's envmap-render
// wires its options to RenderCommand and passes std::cout as the report stream; the library itself
// writes nothing to stdout.
#pragma once

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>

#include "geometry/result.h"
#include "geometry/scene.h"
#include "gl/context.h"
#include "io/environment_source.h"

namespace envmap::gl {

struct RenderCommand {
  std::string mode = "atlas-proj";  // a mode_name(), raytrace included
  std::string backend = "auto";     // context backend (context.h)
  Pose pose;                        // the scene's default view unless set
  bool box_projection = false;
  int face_size = 256;              // cube faces (and wall textures) of the built-in room
  int gutter = 2;
  size_t sphere_triangles = 4000;   // tessellation of the mirror sphere for the GL modes
  float max_direction_error = 0.0f; // UvOptions::max_direction_error of the atlas modes (0 = off)
  std::string out_png;              // empty: no file
  std::string reference_png;        // empty: no file; else the ray-traced reference is written here
  bool compare = true;              // trace the reference and report PSNR / max abs error
  // Empty: the built-in room's procedural walls. Set: the user's six faces (io::load_environment)
  // become the room's wall textures, face F on wall F, which from the centre of the default cube room
  // is cube face F texel for texel (scene.h): the GL modes map the user's environment and the
  // reference traces the same one. face_size stays the size of the faces the GL path maps (resampled
  // from the user's when they differ); an equirectangular source with face_size 0 uses H/2.
  std::optional<io::EnvironmentSource> environment;
  // The renderer built with mip chains (RendererOptions::mipmaps: the atlas's gutter then widened to
  // gl::mipmapped_gutter) and the frame sampled trilinear (FrameOptions::mipmapped).
  bool mipmaps = false;
};

// Renders, writes the PNG(s), and writes a one-line report to `report`:
//   mode=atlas-proj box=0 size=512x512 backend=egl-surfaceless psnr_db=25.69 max_abs=173 pixels=12345
Status run_render_command(const RenderCommand& command, std::ostream& report);

}  // namespace envmap::gl
