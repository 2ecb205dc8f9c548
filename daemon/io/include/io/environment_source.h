// Where a user's environment comes from, and the one entry point that turns it into six faces.
// (The built-in room is not a file: the GL path captures it with gl/room_capture.h, the CPU with
// scene.h's render_cube_faces. A RenderCommand without an EnvironmentSource means that room.)
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/result.h"
#include "io/cube_layout.h"
#include "io/face_images.h"
#include "io/tone_map.h"

namespace envmap::io {

enum class EnvironmentKind : uint8_t {
  FaceFiles,     // six image files, one per face, in GL orientation (face_images.h)
  LayoutFile,    // one image file holding all six faces in a layout (cube_layout.h)
  EquirectFile,  // one 2:1 image file, an equirectangular panorama (equirect.h)
};
// Each file may be PNG, JPEG, Radiance HDR or OpenEXR (io/image_file.h, by content, not by name);
// HDR files are tone-mapped to RGBA8 with `tone` as they are decoded, before any resampling, so the
// faces are always RGBA8 (io/tone_map.h).

struct EnvironmentSource {
  EnvironmentKind kind = EnvironmentKind::FaceFiles;
  std::array<std::string, 6> face_paths;  // FaceFiles: indexed by face_index (+X -X +Y -Y +Z -Z)
  std::string path;                       // LayoutFile, EquirectFile
  CubeLayout layout = CubeLayout::Auto;   // LayoutFile: Auto detects it from the aspect ratio
  int face_size = 0;                      // EquirectFile: 0 means equirect_face_size (height / 2)
  ToneMapping tone{};                     // HDR files: the exposure (io/tone_map.h)
};

// Reads and decodes the file(s) and returns the faces, which always pass check_face_images. Errors
// name the file and what was expected ("ny.png: 256x255 is not square", "room.jpg: image 1000x700:
// its aspect ratio matches no cube layout ...").
Result<FaceImages> load_environment(const EnvironmentSource& source);

// The in-memory entry points (the daemon receives uploads) are faces_from_layout (cube_layout.h),
// faces_from_equirect (equirect.h) and decode_image (image_file.h) + check_face_images.

}  // namespace envmap::io
