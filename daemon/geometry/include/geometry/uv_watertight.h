// A watertightness check for UV buffers: do the output triangles of a closed mesh meet exactly?
//
// Clipping and subdivision cut mesh edges into pieces. Where the two triangles of a mesh edge cut it
// at different points (a T-junction), the buffer still tiles the surface by area, but a rasteriser
// leaves pixel cracks along the edge and the two sides' textures do not meet. So the check works on
// exact bits, not on areas: every output triangle contributes its three segments, each keyed by the
// bits of its two end points (unordered), and in a watertight buffer of a closed mesh every segment
// is used exactly twice, once in each direction (the two triangles beside it wind consistently).
// Where both uses lie on the same cube face the two triangles must also agree on the segment's ends
// in the atlas UVs and q: otherwise the texture tears there. Across a face boundary the UVs differ by
// design (each side samples its own face).
//
// A point is its position and its normal bits, not its position alone. Two distinct points of one
// (sub)triangle, a few ulps apart in barycentric terms (clip points close together on a small
// sub-triangle whose normals vary fast), can round to the same position while their
// interpolated normals differ: the generator then joins them by a triangle with no extent in
// position, and the triangles on either side each end at their own one of the two. Keyed by
// position alone, those two sides would look like one segment whose ends disagree (an attribute
// mismatch), although the surface is closed point by point and a rasteriser, which sees only
// positions, draws no crack there. Keyed by the point, the zero-extent triangle's segments are
// matched like any other. Nothing is lost: a seam where two triangles meet at one position with
// different normals is two open segments instead of one mismatched one, and a crack in position is
// open either way.
//
// Triangles with two corners on the same point have no extent and are skipped (and counted).
// The check expects a mesh that is closed by index (every edge shared by exactly two triangles, as
// the built-in shapes are) and a buffer made without back-face or view culling: culling and open
// meshes leave legitimate once-used segments on their borders.
#pragma once

#include <cstddef>
#include <string>

#include "geometry/uv_buffer.h"

namespace envmap {

struct WatertightReport {
  size_t segments = 0;              // distinct non-degenerate segments
  size_t open_segments = 0;         // used once: a crack or T-junction
  size_t overused_segments = 0;     // used three times or more
  size_t same_direction = 0;        // used twice, both times in the same direction
  size_t attribute_mismatches = 0;  // used twice on one face, an end's UVs or q differing
  size_t degenerate_triangles = 0;  // skipped: two corners on the same point

  bool watertight() const {
    return open_segments == 0 && overused_segments == 0 && same_direction == 0 && attribute_mismatches == 0;
  }
  std::string summary() const;  // "segments 1234, open 0, overused 0, same direction 0, attribute mismatches 0, ..."
};

WatertightReport check_watertight(const UvBuffer& buffer);

}  // namespace envmap
