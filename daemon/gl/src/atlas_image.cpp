#include "gl/atlas_image.h"

#include <array>
#include <cassert>
#include <cmath>
#include <string>

namespace envmap::gl {
namespace {

// A point on edge e of a face at coordinate `along` in [0, 1] (the other coordinate is 0 or 1).
glm::dvec2 edge_point(FaceEdge e, double along) {
  switch (e) {
    case FaceEdge::SMin: return {0.0, along};
    case FaceEdge::SMax: return {1.0, along};
    case FaceEdge::TMin: return {along, 0.0};
    case FaceEdge::TMax: return {along, 1.0};
  }
  return {0.0, 0.0};
}

// Which edge of a face a point with these (s, t) lies on, and the coordinate along it.
bool edge_of(glm::dvec2 st, FaceEdge& e, double& along) {
  constexpr double kEps = 1e-9;
  if (std::abs(st.x) < kEps) { e = FaceEdge::SMin; along = st.y; return true; }
  if (std::abs(st.x - 1.0) < kEps) { e = FaceEdge::SMax; along = st.y; return true; }
  if (std::abs(st.y) < kEps) { e = FaceEdge::TMin; along = st.x; return true; }
  if (std::abs(st.y - 1.0) < kEps) { e = FaceEdge::TMax; along = st.x; return true; }
  return false;
}

// The face other than `self` whose plane (|component| = 1) the cube-edge point d lies on.
CubeFace other_face_on_edge(CubeFace self, glm::dvec3 d) {
  for (int axis = 0; axis < 3; ++axis) {
    if (axis == face_axis(self)) continue;
    if (std::abs(std::abs(d[axis]) - 1.0) < 1e-9) return static_cast<CubeFace>(axis * 2 + (d[axis] > 0.0 ? 0 : 1));
  }
  assert(false && "a face-edge point lies on a second face");
  return self;
}

using NeighbourTable = std::array<std::array<EdgeNeighbour, 4>, 6>;

NeighbourTable derive_neighbours() {
  NeighbourTable table{};
  for (CubeFace f : kAllCubeFaces)
    for (int e = 0; e < 4; ++e) {
      const FaceEdge edge = static_cast<FaceEdge>(e);
      // Two points along the edge fix both the neighbour's edge and the direction it runs.
      const glm::dvec3 a = face_direction(f, edge_point(edge, 0.25));
      const glm::dvec3 b = face_direction(f, edge_point(edge, 0.75));
      const CubeFace g = other_face_on_edge(f, a);
      const glm::dvec3 ca = face_sc_tc_ma(g, a), cb = face_sc_tc_ma(g, b);
      const glm::dvec2 sta((ca.x / std::abs(ca.z) + 1.0) * 0.5, (ca.y / std::abs(ca.z) + 1.0) * 0.5);
      const glm::dvec2 stb((cb.x / std::abs(cb.z) + 1.0) * 0.5, (cb.y / std::abs(cb.z) + 1.0) * 0.5);
      FaceEdge ge = FaceEdge::SMin, ge_b = FaceEdge::SMin;
      double along_a = 0.0, along_b = 0.0;
      [[maybe_unused]] const bool on_a = edge_of(sta, ge, along_a);
      [[maybe_unused]] const bool on_b = edge_of(stb, ge_b, along_b);
      assert(on_a && on_b && ge == ge_b);
      table[static_cast<size_t>(face_index(f))][static_cast<size_t>(e)] = {g, ge, along_b < along_a};
    }
  return table;
}

uint8_t to_byte(float v) { return static_cast<uint8_t>(std::fmin(std::fmax(v + 0.5f, 0.0f), 255.0f)); }

void fill_cell(const CubeFaces& faces, const AtlasLayout& layout, CubeFace f, Image& out) {
  const int n = layout.face_size, g = layout.gutter;
  const glm::ivec2 origin = layout.inner_origin(f);
  const Image& face = faces[static_cast<size_t>(face_index(f))];
  const double inv_n = 1.0 / static_cast<double>(n);
  for (int j = -g; j < n + g; ++j) {
    uint8_t* row = out.pixel(origin.x - g, origin.y + j);
    for (int i = -g; i < n + g; ++i, row += 4) {
      if (i >= 0 && i < n && j >= 0 && j < n) {
        const uint8_t* p = face.pixel(i, j);
        row[0] = p[0], row[1] = p[1], row[2] = p[2], row[3] = p[3];
        continue;
      }
      // Double for the direction: far gutter texels of large faces need the sub-texel placement.
      const glm::dvec2 st((i + 0.5) * inv_n, (j + 0.5) * inv_n);
      const glm::vec4 c = sample_cube(faces, glm::vec3(face_direction(f, st)));
      for (int k = 0; k < 4; ++k) row[k] = to_byte(c[k]);
    }
  }
}

bool is_used_cell(const AtlasLayout& layout, glm::ivec2 cell) {
  for (CubeFace f : kAllCubeFaces)
    if (layout.cell_of(f) == cell) return true;
  return false;
}

}  // namespace

EdgeNeighbour edge_neighbour(CubeFace face, FaceEdge edge) {
  static const NeighbourTable table = derive_neighbours();
  return table[static_cast<size_t>(face_index(face))][static_cast<size_t>(edge)];
}

Status build_atlas_image(const CubeFaces& faces, const AtlasLayout& layout, Image& out) {
  if (Status s = layout.validate(); !s) return s;
  if (Status s = validate_cube_faces(faces); !s) return s;
  if (faces[0].width != layout.face_size)
    return Error{"cube faces are " + std::to_string(faces[0].width) + " texels wide, the atlas layout wants " +
                 std::to_string(layout.face_size)};
  if (out.width != layout.width() || out.height != layout.height()) out = Image(layout.width(), layout.height());

  const glm::ivec2 cells = layout.grid_cells();
  const int cs = layout.cell_size();
  for (int cy = 0; cy < cells.y; ++cy)
    for (int cx = 0; cx < cells.x; ++cx) {
      if (is_used_cell(layout, {cx, cy})) continue;
      for (int y = cy * cs; y < (cy + 1) * cs; ++y)
        for (int x = cx * cs; x < (cx + 1) * cs; ++x) {
          uint8_t* p = out.pixel(x, y);
          p[0] = p[1] = p[2] = 0;
          p[3] = 255;
        }
    }
  for (CubeFace f : kAllCubeFaces) fill_cell(faces, layout, f, out);
  return ok_status();
}

int exact_atlas_levels(const AtlasLayout& layout) {
  int levels = 1;
  // Level k exists when N and g are divisible by 2^k and g / 2^k >= 1.
  while (true) {
    const int d = 1 << levels;
    if (layout.face_size % d != 0 || layout.gutter % d != 0 || layout.gutter / d < 1) break;
    ++levels;
  }
  return levels;
}

AtlasLayout atlas_level_layout(const AtlasLayout& layout, int level) {
  assert(level >= 0 && level < exact_atlas_levels(layout));
  AtlasLayout l = layout;
  l.face_size = layout.face_size >> level;
  l.gutter = layout.gutter >> level;
  return l;
}

Result<std::vector<Image>> build_atlas_mip_chain(const CubeFaces& faces, const AtlasLayout& layout, bool complete_to_1x1) {
  std::vector<Image> levels;
  const int exact = exact_atlas_levels(layout);
  CubeFaces level_faces = faces;
  for (int k = 0; k < exact; ++k) {
    if (k > 0) {
      CubeFaces smaller;
      for (size_t f = 0; f < 6; ++f) box_downsample(level_faces[f], smaller[f]);
      level_faces = std::move(smaller);
    }
    Image atlas;
    if (Status s = build_atlas_image(level_faces, atlas_level_layout(layout, k), atlas); !s) return s.error();
    levels.push_back(std::move(atlas));
  }
  if (complete_to_1x1) {
    while (levels.back().width > 1 || levels.back().height > 1) {
      Image next;
      box_downsample(levels.back(), next);
      levels.push_back(std::move(next));
    }
  }
  return levels;
}

}  // namespace envmap::gl
