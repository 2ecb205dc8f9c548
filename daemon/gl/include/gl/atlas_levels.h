// The atlas texture's levels as they are kept on the CPU between uploads: level 0, and with mipmaps
// the exact levels (each from box-filtered faces with its own gutters, atlas_image.h) plus, where GL
// needs a chain down to 1x1, the approximate tail. Kept, with the box-filtered faces of every exact
// level, so that when some faces change only what they feed is rebuilt and re-uploaded: a camera
// refreshing one face does not pay for six.
#pragma once

#include <vector>

#include "common/result.h"
#include "geometry/atlas_layout.h"
#include "geometry/cube_face.h"
#include "geometry/image.h"
#include "gl/atlas_image.h"
#include "gl/cube_faces.h"

namespace envmap::gl {

enum class AtlasMips {
  None,           // level 0 only
  Exact,          // levels 0 .. exact_atlas_levels - 1 (GL_TEXTURE_MAX_LEVEL ends the chain there)
  CompleteTo1x1,  // those, then box filters of the last exact level down to 1x1 (GLES 2)
};

struct AtlasLevels {
  AtlasLayout layout{};
  AtlasMips mips = AtlasMips::None;
  std::vector<Image> images;           // level 0 first; what the texture holds
  std::vector<CubeFaces> level_faces;  // the faces of exact levels 1 .. (level 0's are the caller's)
};

// Builds every level of `faces` in `out`, reusing its storage where the sizes match. Equal, level for
// level, to build_atlas_mip_chain (or build_atlas_image for AtlasMips::None).
Status build_atlas_levels(const CubeFaces& faces, const AtlasLayout& layout, AtlasMips mips, AtlasLevels& out);

// The texels of each level that an update rewrote: rects[k] is within images[k].
using AtlasLevelRects = std::vector<std::vector<AtlasRect>>;

// `faces` are the faces `levels` was built from with those in `changed` replaced (same size). Rebuilds
// in place what they feed: the changed faces' box-filtered copies, and at each exact level the texels
// of update_atlas_image. The approximate tail levels are box filters of the whole last exact level, so
// they are rebuilt whole (a changed gutter or face spreads into every tail level anyway, and the
// tail together is a third of that level). The result equals build_atlas_levels of `faces` bit for
// bit. On failure (faces of another size, levels never built) nothing is changed.
Result<AtlasLevelRects> update_atlas_levels(const CubeFaces& faces, FaceMask changed, AtlasLevels& levels);

}  // namespace envmap::gl
