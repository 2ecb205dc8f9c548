#include "protocol/messages.h"

namespace envmap::protocol {

AtlasExtent atlas_extent(AtlasLayout layout, uint32_t face_size, uint32_t gutter) {
  const uint64_t cell = uint64_t{face_size} + 2 * uint64_t{gutter};
  switch (layout) {
    case AtlasLayout::Grid3x2: return {3 * cell, 2 * cell};
    case AtlasLayout::Strip6x1: return {6 * cell, cell};
    case AtlasLayout::HorizontalCross: return {4 * cell, 3 * cell};
  }
  return {};
}

uint32_t atlas_level_count(uint32_t face_size, uint32_t gutter) {
  if (face_size == 0 || gutter == 0) return 0;
  uint32_t levels = 1;
  while (levels <= kMaxAtlasLevel) {
    const uint32_t d = 1u << levels;
    if (face_size % d != 0 || gutter % d != 0 || gutter / d < 1) break;
    ++levels;
  }
  return levels;
}

AtlasExtent AtlasReply::extent() const {
  // A level past 31 would shift out every bit; the decoder refuses any past kMaxAtlasLevel first.
  if (level > kMaxAtlasLevel) return {};
  return atlas_extent(atlas_layout, face_size >> level, gutter >> level);
}

}  // namespace envmap::protocol
