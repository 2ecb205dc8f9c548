#include "gl/atlas_levels.h"

#include <string>

namespace envmap::gl {
namespace {

int exact_levels_of(const AtlasLayout& layout, AtlasMips mips) {
  return mips == AtlasMips::None ? 1 : exact_atlas_levels(layout);
}

// Box filters of `images[first - 1]` down to 1x1 from level `first` on, reusing the storage there.
void build_tail(std::vector<Image>& images, size_t first) {
  size_t k = first;
  while (images[k - 1].width > 1 || images[k - 1].height > 1) {
    if (images.size() <= k) images.emplace_back();
    box_downsample(images[k - 1], images[k]);
    ++k;
  }
  images.resize(k);
}

}  // namespace

Status build_atlas_levels(const CubeFaces& faces, const AtlasLayout& layout, AtlasMips mips, AtlasLevels& out) {
  if (Status s = layout.validate(); !s) return s;
  const int exact = exact_levels_of(layout, mips);
  out.layout = layout;
  out.mips = mips;
  out.images.resize(static_cast<size_t>(exact));
  out.level_faces.resize(static_cast<size_t>(exact - 1));
  if (Status s = build_atlas_image(faces, layout, out.images[0]); !s) {
    out.images.clear();  // marks the levels as never built
    return s;
  }
  for (int k = 1; k < exact; ++k) {
    const CubeFaces& above = k == 1 ? faces : out.level_faces[static_cast<size_t>(k - 2)];
    CubeFaces& level = out.level_faces[static_cast<size_t>(k - 1)];
    for (size_t f = 0; f < 6; ++f) box_downsample(above[f], level[f]);
    if (Status s = build_atlas_image(level, atlas_level_layout(layout, k), out.images[static_cast<size_t>(k)]); !s) {
      out.images.clear();
      return s;
    }
  }
  if (mips == AtlasMips::CompleteTo1x1) build_tail(out.images, static_cast<size_t>(exact));
  return ok_status();
}

Result<AtlasLevelRects> update_atlas_levels(const CubeFaces& faces, FaceMask changed, AtlasLevels& levels) {
  const AtlasLayout& layout = levels.layout;
  const int exact = levels.images.empty() ? 0 : exact_levels_of(layout, levels.mips);
  if (exact == 0 || levels.images.size() < static_cast<size_t>(exact) ||
      levels.level_faces.size() != static_cast<size_t>(exact - 1))
    return Error{"atlas update: the atlas levels were never built"};
  if (Status s = validate_cube_faces(faces); !s) return s.error();
  if (faces[0].width != layout.face_size)
    return Error{"atlas update: faces of " + std::to_string(faces[0].width) + " texels, the atlas has " +
                 std::to_string(layout.face_size) + " (a new face size needs a full build)"};
  AtlasLevelRects rects(levels.images.size());
  if (changed.none()) return rects;

  if (Status s = update_atlas_image(faces, layout, changed, levels.images[0]); !s) return s.error();
  rects[0] = changed_atlas_rects(layout, changed);
  for (int k = 1; k < exact; ++k) {
    const size_t ki = static_cast<size_t>(k);
    const CubeFaces& above = k == 1 ? faces : levels.level_faces[ki - 2];
    CubeFaces& level = levels.level_faces[ki - 1];
    for (size_t f = 0; f < 6; ++f)
      if (changed.test(f)) box_downsample(above[f], level[f]);  // a face's box filter reads only that face
    const AtlasLayout level_layout = atlas_level_layout(layout, k);
    if (Status s = update_atlas_image(level, level_layout, changed, levels.images[ki]); !s) return s.error();
    rects[ki] = changed_atlas_rects(level_layout, changed);
  }
  for (size_t k = static_cast<size_t>(exact); k < levels.images.size(); ++k) {
    box_downsample(levels.images[k - 1], levels.images[k]);
    rects[k] = {AtlasRect{0, 0, levels.images[k].width, levels.images[k].height}};
  }
  return rects;
}

}  // namespace envmap::gl
