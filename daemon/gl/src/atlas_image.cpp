#include "gl/atlas_image.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstring>
#include <optional>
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
  // Each edge: the coordinate that is constant along it (0: s, 1: t) and its value there.
  struct Side {
    int fixed;
    double value;
    FaceEdge edge;
  };
  constexpr Side kSides[] = {
      {0, 0.0, FaceEdge::SMin}, {0, 1.0, FaceEdge::SMax}, {1, 0.0, FaceEdge::TMin}, {1, 1.0, FaceEdge::TMax}};
  for (const Side& side : kSides) {
    if (std::abs(st[side.fixed] - side.value) < kEps) {
      e = side.edge;
      along = st[1 - side.fixed];
      return true;
    }
  }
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

// The direction the gutter rule extends gutter texel (i, j) of face f to (inv_n = 1/N). Double for the
// direction (far gutter texels of large faces need the sub-texel placement), then float, as the
// sample is taken: classifying a texel by the face it samples and sampling it see the same vector.
glm::vec3 gutter_direction(CubeFace f, int i, int j, double inv_n) {
  return glm::vec3(face_direction(f, glm::dvec2((i + 0.5) * inv_n, (j + 0.5) * inv_n)));
}

// A face's gutter in face texel coordinates, [i0, i1) x [j0, j1), as eight regions. An edge strip lies
// beyond one edge only, and every texel of it samples the face across that edge: its direction's
// component past the edge exceeds the face's own (1) by at least 1/N and the third stays under 1, a
// margin far beyond float rounding, so select_face gives edge_neighbour's face throughout. A corner
// (g x g, beyond two edges) lands on either corner face and is classified texel by texel. A face
// refresh so finds the gutter texels of a changed face without recomputing every direction.
struct GutterRegion {
  int i0, i1, j0, j1;
  std::optional<FaceEdge> edge;  // an edge strip; none: a corner
};
std::array<GutterRegion, 8> gutter_regions(int n, int g) {
  return {{{-g, 0, 0, n, FaceEdge::SMin},
           {n, n + g, 0, n, FaceEdge::SMax},
           {0, n, -g, 0, FaceEdge::TMin},
           {0, n, n, n + g, FaceEdge::TMax},
           {-g, 0, -g, 0, std::nullopt},
           {n, n + g, -g, 0, std::nullopt},
           {-g, 0, n, n + g, std::nullopt},
           {n, n + g, n, n + g, std::nullopt}}};
}

bool in_mask(FaceMask mask, CubeFace f) { return mask.test(static_cast<size_t>(face_index(f))); }

// Writes face f's cell: its inner rectangle when f is in `changed`, and the gutter texels whose
// sample comes from a face in `changed`. The full build passes every face, a face refresh only the
// changed ones; one code path, so the two cannot differ by a bit.
void fill_cell(const CubeFaces& faces, const AtlasLayout& layout, CubeFace f, FaceMask changed, Image& out) {
  const int n = layout.face_size, g = layout.gutter;
  const glm::ivec2 origin = layout.inner_origin(f);
  if (in_mask(changed, f)) {
    const Image& face = faces[static_cast<size_t>(face_index(f))];
    for (int j = 0; j < n; ++j)
      std::memcpy(out.pixel(origin.x, origin.y + j), face.pixel(0, j), static_cast<size_t>(n) * 4);
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  // sample_cube(faces, d), with the face it selects known first.
  auto put_sample = [&](int i, int j, CubeFace source, glm::vec3 d) {
    const glm::vec2 st = face_st(source, d);
    const glm::vec4 c = sample_bilinear(faces[static_cast<size_t>(face_index(source))], st.x, st.y);
    uint8_t* p = out.pixel(origin.x + i, origin.y + j);
    for (int k = 0; k < 4; ++k) p[k] = to_byte(c[k]);
  };
  for (const GutterRegion& r : gutter_regions(n, g)) {
    if (r.edge) {
      const CubeFace source = edge_neighbour(f, *r.edge).face;
      if (!in_mask(changed, source)) continue;
      for (int j = r.j0; j < r.j1; ++j)
        for (int i = r.i0; i < r.i1; ++i) {
          const glm::vec3 d = gutter_direction(f, i, j, inv_n);
          assert(select_face(d) == source);
          put_sample(i, j, source, d);
        }
      continue;
    }
    for (int j = r.j0; j < r.j1; ++j)
      for (int i = r.i0; i < r.i1; ++i) {
        const glm::vec3 d = gutter_direction(f, i, j, inv_n);
        const CubeFace source = select_face(d);
        if (in_mask(changed, source)) put_sample(i, j, source, d);
      }
  }
}

Status check_faces_fit(const CubeFaces& faces, const AtlasLayout& layout) {
  if (Status s = layout.validate(); !s) return s;
  if (Status s = validate_cube_faces(faces); !s) return s;
  if (faces[0].width != layout.face_size)
    return Error{"cube faces are " + std::to_string(faces[0].width) + " texels wide, the atlas layout wants " +
                 std::to_string(layout.face_size)};
  return ok_status();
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
  if (Status s = check_faces_fit(faces, layout); !s) return s;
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
  for (CubeFace f : kAllCubeFaces) fill_cell(faces, layout, f, FaceMask().set(), out);
  return ok_status();
}

Status update_atlas_image(const CubeFaces& faces, const AtlasLayout& layout, FaceMask changed, Image& atlas) {
  if (Status s = check_faces_fit(faces, layout); !s) return s;
  if (!atlas.is(layout.width(), layout.height()))
    return Error{"atlas update: the atlas image is " + std::to_string(atlas.width) + "x" +
                 std::to_string(atlas.height) + ", the layout's is " + std::to_string(layout.width()) + "x" +
                 std::to_string(layout.height())};
  if (changed.none()) return ok_status();
  for (CubeFace f : kAllCubeFaces) fill_cell(faces, layout, f, changed, atlas);
  return ok_status();
}

std::vector<AtlasRect> changed_atlas_rects(const AtlasLayout& layout, FaceMask changed) {
  std::vector<AtlasRect> rects;
  if (!layout.validate() || changed.none()) return rects;
  const int n = layout.face_size, g = layout.gutter;
  for (CubeFace f : kAllCubeFaces)
    if (in_mask(changed, f)) {
      const glm::ivec2 o = layout.inner_origin(f);
      rects.push_back({o.x, o.y, n, n});
    }
  const double inv_n = 1.0 / static_cast<double>(n);
  for (CubeFace f : kAllCubeFaces) {
    const glm::ivec2 o = layout.inner_origin(f);
    for (const GutterRegion& r : gutter_regions(n, g)) {
      if (r.i1 <= r.i0 || r.j1 <= r.j0) continue;  // no gutter
      if (r.edge) {
        if (in_mask(changed, edge_neighbour(f, *r.edge).face))
          rects.push_back({o.x + r.i0, o.y + r.j0, r.i1 - r.i0, r.j1 - r.j0});
        continue;
      }
      // A corner: the bounding box of its texels that sample a changed face.
      int i_min = r.i1, i_max = r.i0 - 1, j_min = r.j1, j_max = r.j0 - 1;
      for (int j = r.j0; j < r.j1; ++j)
        for (int i = r.i0; i < r.i1; ++i) {
          if (!in_mask(changed, select_face(gutter_direction(f, i, j, inv_n)))) continue;
          i_min = std::min(i_min, i), i_max = std::max(i_max, i);
          j_min = std::min(j_min, j), j_max = std::max(j_max, j);
        }
      if (i_max >= i_min) rects.push_back({o.x + i_min, o.y + j_min, i_max - i_min + 1, j_max - j_min + 1});
    }
  }
  return rects;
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

int mipmapped_gutter(int face_size, int gutter) {
  if (gutter < AtlasLayout::kMinGutter || gutter > face_size) return gutter;  // for validate to refuse
  int levels_needed = 0;  // k: faces of face_size / 2^k <= kMipChainFaceSize, each halving exact
  while ((face_size >> levels_needed) > kMipChainFaceSize && face_size % (2 << levels_needed) == 0) ++levels_needed;
  int power = 1;
  while (power < gutter) power *= 2;
  return std::min({std::max(power, 1 << levels_needed), AtlasLayout::kMaxGutter, face_size});
}

AtlasLayout atlas_level_layout(const AtlasLayout& layout, int level) {
  assert(level >= 0 && level < exact_atlas_levels(layout));
  AtlasLayout l = layout;
  l.face_size = layout.face_size >> level;
  l.gutter = layout.gutter >> level;
  return l;
}

Result<std::vector<Image>> build_atlas_mip_chain(const CubeFaces& faces, const AtlasLayout& layout,
                                                 bool complete_to_1x1) {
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
