#include "geometry/atlas_layout.h"

#include <algorithm>
#include <string>

#include "common/enum_names.h"

namespace envmap {

namespace {

constexpr EnumName<AtlasArrangement> kArrangementNames[] = {{AtlasArrangement::Grid3x2, "3x2"},
                                                            {AtlasArrangement::Strip6x1, "6x1"},
                                                            {AtlasArrangement::HorizontalCross, "cross"}};

}  // namespace

std::string_view arrangement_name(AtlasArrangement a) { return name_of(kArrangementNames, a, "?"); }

Result<AtlasArrangement> parse_arrangement(std::string_view name) {
  return parse_name(kArrangementNames, name, "atlas layout");
}

Status AtlasLayout::validate() const {
  if (face_size < 1 || face_size > kMaxFaceSize)
    return Error{"atlas face size " + std::to_string(face_size) + " out of range [1, " + std::to_string(kMaxFaceSize) +
                 "]"};
  const int max_gutter = std::min(kMaxGutter, face_size);
  if (gutter == 0)
    return Error{
        "atlas gutter 0 is refused: bilinear filtering at a face's edge would read the next cell's texels, "
        "a visible seam; use at least 1 (default 2)"};
  if (gutter < kMinGutter || gutter > max_gutter)
    return Error{"atlas gutter " + std::to_string(gutter) + " out of range [" + std::to_string(kMinGutter) + ", " +
                 std::to_string(max_gutter) + "]"};
  return ok_status();
}

glm::ivec2 AtlasLayout::grid_cells() const {
  switch (arrangement) {
    case AtlasArrangement::Grid3x2: return {3, 2};
    case AtlasArrangement::Strip6x1: return {6, 1};
    case AtlasArrangement::HorizontalCross: return {4, 3};
  }
  return {3, 2};
}

glm::ivec2 AtlasLayout::cell_of(CubeFace f) const {
  const int i = face_index(f);
  switch (arrangement) {
    case AtlasArrangement::Grid3x2: return {i % 3, i / 3};
    case AtlasArrangement::Strip6x1: return {i, 0};
    case AtlasArrangement::HorizontalCross: {
      // .  +Y  .  .  /  -X +Z +X -Z  /  .  -Y  .  .
      static constexpr std::array<glm::ivec2, 6> kCross = {glm::ivec2{2, 1}, glm::ivec2{0, 1}, glm::ivec2{1, 0},
                                                           glm::ivec2{1, 2}, glm::ivec2{1, 1}, glm::ivec2{3, 1}};
      return kCross[static_cast<size_t>(i)];
    }
  }
  return {0, 0};
}

glm::ivec2 AtlasLayout::inner_origin(CubeFace f) const { return cell_of(f) * cell_size() + glm::ivec2(gutter); }

template <class T>
static glm::vec<2, T> uv_in_atlas(const AtlasLayout& layout, CubeFace f, glm::vec<2, T> st) {
  const glm::vec<2, T> origin(layout.inner_origin(f));
  const glm::vec<2, T> size(T(layout.width()), T(layout.height()));
  return (origin + st * T(layout.face_size)) / size;
}

glm::vec2 AtlasLayout::atlas_uv(CubeFace f, glm::vec2 st) const { return uv_in_atlas(*this, f, st); }
glm::dvec2 AtlasLayout::atlas_uv(CubeFace f, glm::dvec2 st) const { return uv_in_atlas(*this, f, st); }

AtlasLayout::UvRect AtlasLayout::inner_rect_uv(CubeFace f) const {
  return {atlas_uv(f, glm::vec2(0.0f)), atlas_uv(f, glm::vec2(1.0f))};
}

}  // namespace envmap
