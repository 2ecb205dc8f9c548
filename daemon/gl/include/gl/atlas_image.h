// The atlas texture's pixels, built on the CPU (so the gutter logic is testable without GL): each
// face in its inner rectangle of the AtlasLayout, and a gutter around it filled from the neighbouring
// faces, so that bilinear filtering across a face edge is seamless and nothing bleeds in from a face
// that merely sits next to it in the atlas.
//
// Gutter rule: a gutter texel of face F at (i, j) (outside [0, N)^2) has its centre at
// st = ((i + 0.5)/N, (j + 0.5)/N), beyond F's edge; extended onto F's plane that is the direction
// d = face_direction(F, st), and the texel takes sample_cube(faces, d): the face d really falls on
// (never F), bilinearly at d's exact central projection. That is the texel just across the edge,
// oriented as the GL cube-face table orients it, with sub-texel placement right. Corner gutter texels
// (beyond two edges) follow the same rule: d points past the cube corner, and lands on whichever of
// the three corner faces the tie rule gives it. Cells the arrangement leaves unused are opaque black.
#pragma once

#include <vector>

#include "common/result.h"
#include "geometry/atlas_layout.h"
#include "geometry/cube_face.h"
#include "geometry/image.h"
#include "gl/cube_faces.h"

namespace envmap::gl {

// A face's four edges in (s, t).
enum class FaceEdge : uint8_t { SMin = 0, SMax = 1, TMin = 2, TMax = 3 };

// What lies across one face edge: the face, the edge of it that is the same cube edge, and whether the
// coordinate along the edge runs the other way there (reversed: along = a on ours is 1 - a on theirs).
struct EdgeNeighbour {
  CubeFace face;
  FaceEdge edge;
  bool reversed;
};

// Worked out once from face_direction / face_st, not typed in, so it cannot disagree with the table.
EdgeNeighbour edge_neighbour(CubeFace face, FaceEdge edge);

// Fills `out` (reused when it has the size already) with the atlas of `faces`; the faces must
// validate and be layout.face_size wide, and the layout must validate.
Status build_atlas_image(const CubeFaces& faces, const AtlasLayout& layout, Image& out);

// A rectangle of atlas texels (column x, row y of its first texel).
struct AtlasRect {
  int x = 0, y = 0, width = 0, height = 0;
  friend bool operator==(const AtlasRect&, const AtlasRect&) = default;
};

// After the faces in `changed` were replaced, rewrites in `atlas` (built by build_atlas_image with this
// layout) exactly the texels whose content comes from them: their inner rectangles, and the gutter
// texels (of any face) that the gutter rule samples from a changed face. The result equals
// build_atlas_image of the same faces bit for bit; it is the same per-texel code.
Status update_atlas_image(const CubeFaces& faces, const AtlasLayout& layout, FaceMask changed, Image& atlas);

// Where update_atlas_image writes, as rectangles to re-upload: each changed face's inner rectangle,
// the g-texel gutter strip along every edge whose neighbour across it changed (all of a strip samples
// that neighbour), and in each g x g gutter corner the bounding box of its texels sampled from a
// changed face.
std::vector<AtlasRect> changed_atlas_rects(const AtlasLayout& layout, FaceMask changed);

// Mip levels whose faces and gutters are exact: level k has faces of N/2^k and gutters of g/2^k
// texels, which needs both to stay integers and the gutter at least one texel (so a 3x2 atlas of
// N = 128, g = 4 has levels 0..2). Always >= 1. Every level is in the same layout as level 0, so
// normalised (u, v) address the same face texel at each, and each level's gutters are filled by the
// gutter rule from that level's faces (build_atlas_mip_chain): the chain is seamless as deep as it
// goes. Deeper it cannot be: the gutter's share of the atlas is fixed, and below one texel of it a
// bilinear lookup at a face edge reads the next cell. The protocol's atlas_level_count is this rule.
int exact_atlas_levels(const AtlasLayout& layout);

// How deep a mipmapped atlas needs to go: down to faces of this many texels. How well mipmapped
// atlas-proj agrees with mipmapped cubemap-vertex depends on the last level's face size, whatever N,
// and stops improving below faces of 16 texels (the figures: docs/accuracy.md, "How deep the mip
// chain goes").
inline constexpr int kMipChainFaceSize = 16;

// The gutter of a mipmapped atlas of faces of `face_size` texels when `gutter` is asked for: the gutter
// rounded up to a power of two 2^k, and at least the 2^k whose level k has faces of
// kMipChainFaceSize texels or fewer (k stops earlier where face_size stops halving exactly), capped
// at min(AtlasLayout::kMaxGutter, face_size). The asked gutter is a minimum. With it exact_atlas_levels
// reaches faces of 16 (N = 256: gutter 16, levels 0..4; N = 512: 32; N = 1024: 64), or, past the cap
// (N >= 2048), faces of N/64; an asked gutter of N/4 (N <= 256) reaches faces of 4. What it costs:
// an atlas of (1 + 2g/N)^2 times the faces' texels, about 1.27 at g = N/16 against 1.03 for N = 256,
// g = 2 (+23%), then 4/3 of that for the chain. A gutter outside [1, face_size] is returned as it
// is, for AtlasLayout::validate to refuse (a gutter of 0 stays a refused seam, mipmaps or not).
int mipmapped_gutter(int face_size, int gutter);
// The layout of level `level` (< exact_atlas_levels).
AtlasLayout atlas_level_layout(const AtlasLayout& layout, int level);

// Level 0 .. exact_atlas_levels - 1, each built from box-filtered faces (level k's faces: level 0's
// box-filtered k times, the same texels as the native cube map's level k) with its own gutters
// refilled from the neighbouring faces of that level by the gutter rule above (a box filter of the
// level above would smear gutters and faces into each other). With
// complete_to_1x1 (GLES 2 has no GL_TEXTURE_MAX_LEVEL, so a mipmapped texture needs every level) the
// chain continues down to 1x1 by box-filtering the last exact atlas level: those levels are only
// approximately seamless, and only minified far enough to reach them.
Result<std::vector<Image>> build_atlas_mip_chain(const CubeFaces& faces, const AtlasLayout& layout,
                                                 bool complete_to_1x1);

}  // namespace envmap::gl
