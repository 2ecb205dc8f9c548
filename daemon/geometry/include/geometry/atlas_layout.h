// Where the six faces sit in the one 2D atlas texture.
//
// Each face occupies a square cell of (face_size + 2*gutter) texels; the face's own texels are the
// inner face_size x face_size rectangle, the gutter around it is filled from the neighbouring faces
// (by the GL side) so that bilinear filtering is seamless across face edges. Atlas row 0 is v = 0 (the
// first row glTexImage2D uploads); a face's (s, t) maps into its inner rectangle with s along +u and
// t along +v, with no rotation, in every arrangement.
//
// A gutter of 0 is refused (validate), wherever the layout comes from (envmapd's option and config,
// a get_uvs request, envmap-render --gutter): bilinear filtering at a face's edge then mixes in the
// texels of whatever cell is next in the atlas, a seam with errors up to 128/255, and no
// mode needs it: the native cube-map modes use no atlas at all. A mipmapped atlas needs more: its
// chain is seamless only while the gutter keeps a texel at each level, so a renderer built with
// mipmaps widens the gutter it is given (gl/atlas_image.h, mipmapped_gutter; 16 for faces of 256).
//
//   Grid3x2 (default)    Strip6x1                   HorizontalCross (4x3 cells)
//   +X -X +Y             +X -X +Y -Y +Z -Z           .  +Y  .  .
//   -Y +Z -Z                                        -X +Z +X -Z
//                                                    .  -Y  .  .
#pragma once

#include <string_view>

#include <glm/vec2.hpp>

#include "common/result.h"
#include "geometry/cube_face.h"

namespace envmap {

enum class AtlasArrangement { Grid3x2, Strip6x1, HorizontalCross };

std::string_view arrangement_name(AtlasArrangement a);  // "3x2", "6x1", "cross"
Result<AtlasArrangement> parse_arrangement(std::string_view name);

struct AtlasLayout {
  int face_size = 512;  // texels along a face edge
  int gutter = 2;       // texels of border on each side of a face
  AtlasArrangement arrangement = AtlasArrangement::Grid3x2;

  static constexpr int kMaxFaceSize = 8192;
  static constexpr int kMinGutter = 1;
  static constexpr int kMaxGutter = 64;

  Status validate() const;  // face_size in [1, kMaxFaceSize], gutter in [1, min(kMaxGutter, face_size)]

  int cell_size() const { return face_size + 2 * gutter; }
  glm::ivec2 grid_cells() const;  // cells across and down
  int width() const { return grid_cells().x * cell_size(); }
  int height() const { return grid_cells().y * cell_size(); }

  glm::ivec2 cell_of(CubeFace f) const;  // (column, row) of the face's cell
  // Texel coordinates of the first texel of the face's inner rectangle (column, row).
  glm::ivec2 inner_origin(CubeFace f) const;

  // Normalised atlas (u, v) of face coordinates (s, t) in [0, 1]^2.
  glm::vec2 atlas_uv(CubeFace f, glm::vec2 st) const;
  glm::dvec2 atlas_uv(CubeFace f, glm::dvec2 st) const;
  // The face's inner rectangle in normalised atlas coordinates: {min, max}.
  struct UvRect {
    glm::vec2 min, max;
  };
  UvRect inner_rect_uv(CubeFace f) const;

  friend bool operator==(const AtlasLayout&, const AtlasLayout&) = default;
};

}  // namespace envmap
