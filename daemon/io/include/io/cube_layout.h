// One image holding all six faces in a common arrangement. N is the face size; cells are N x N,
// (column, row) counted from the image's top-left; "GL orientation" means the face image exactly as
// cube_face.h defines it (column i is s, row 0 is t = 0: the image glTexImage2D uploads for that
// cube-map target, which is also the DirectX orientation).
//
//   horizontal-cross (4N x 3N)      vertical-cross (3N x 4N)
//       .  +Y  .   .                    .  +Y  .
//      -X  +Z  +X  -Z                  -X  +Z  +X
//       .  -Y  .   .                    .  -Y  .
//                                       .  -Z* .        * -Z turned by 180 degrees
//
//   strip-6x1 (6N x N)   +X -X +Y -Y +Z -Z            grid-3x2 (3N x 2N)   +X -X +Y
//                                                                          -Y +Z -Z
//
// The crosses are the "cube map cross" of Humus's cube maps, AMD CubeMapGen and cmft: with every face
// in GL orientation the horizontal cross folds into the cube with no seam (+Z's right edge is +X's
// left edge, +Y's bottom edge is +Z's top edge, and so on), so no face is turned. In the vertical cross
// -Z sits below -Y, where only a half turn makes its edge meet -Y's bottom edge: that is the
// convention of those tools too. Strip and grid faces are all in GL orientation, in face_index order
// (the grid is the atlas's default 3x2 arrangement, docs/DESIGN.md). Cells a cross leaves empty are
// ignored on input and opaque black on output.
#pragma once

#include <cstdint>
#include <string_view>

#include "common/result.h"
#include "geometry/image.h"
#include "io/face_images.h"

namespace envmap::io {

enum class CubeLayout : uint8_t { Auto, HorizontalCross, VerticalCross, Strip6x1, Grid3x2 };

// "auto", "horizontal-cross", "vertical-cross", "strip-6x1", "grid-3x2".
std::string_view layout_name(CubeLayout layout);
// The names above; the error lists them.
Result<CubeLayout> parse_cube_layout(std::string_view name);

// Picks the layout whose aspect ratio the size has exactly (4:3, 3:4, 6:1, 3:2); the error says which
// ratios are accepted (and suggests an equirectangular panorama for 2:1).
Result<CubeLayout> detect_cube_layout(int width, int height);

// Cells across and down of a layout (not Auto: asserted).
struct LayoutGrid {
  int columns;
  int rows;
};
LayoutGrid layout_grid(CubeLayout layout);

// The six faces of `image`, laid out as `layout` (Auto: detect_cube_layout). Fails, naming the size
// and the layout, when the image is empty or inconsistent, or is not columns*N x rows*N, or N exceeds
// kMaxFaceSize.
Result<FaceImages> faces_from_layout(const Image& image, CubeLayout layout);

// The inverse: the faces (which must pass check_face_images) laid out as `layout` (not Auto). Tests
// and tools that export an environment use it.
Result<Image> layout_from_faces(const FaceImages& faces, CubeLayout layout);

}  // namespace envmap::io
