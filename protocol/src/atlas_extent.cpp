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

AtlasExtent AtlasReply::extent() const { return atlas_extent(atlas_layout, face_size, gutter); }

}  // namespace envmap::protocol
