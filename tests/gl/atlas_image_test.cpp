// The atlas gutters on the CPU: the neighbour table, orientation, the gutter rule, seamless bilinear
// filtering across face edges, and mip levels that keep their gutters.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include <glm/geometric.hpp>

#include "gl/atlas_image.h"
#include "noise_faces.h"

namespace envmap::gl {
namespace {

// A smooth colour field over directions: any misplaced or misoriented gutter texel shows up as an error
// far above the field's bilinear interpolation error.
glm::vec3 field(glm::dvec3 d) {
  const glm::dvec3 u = glm::normalize(d);
  return glm::vec3((u * 0.5 + 0.5) * 255.0);
}

CubeFaces field_faces(int n) {
  CubeFaces faces;
  for (CubeFace f : kAllCubeFaces) {
    Image img(n, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::vec3 c = field(face_direction(f, glm::dvec2((i + 0.5) / n, (j + 0.5) / n)));
        uint8_t* p = img.pixel(i, j);
        for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(std::lround(c[k]));
        p[3] = 255;
      }
    faces[static_cast<size_t>(face_index(f))] = std::move(img);
  }
  return faces;
}

// The largest difference, over the colour channels of every texel of every face's cell (its gutters
// included), between an atlas image and the field at the texel centre's direction: how far an atlas
// built from field_faces, or one of its mip levels, strays from the environment it stands for.
double worst_field_error(const Image& atlas, const AtlasLayout& layout) {
  const int n = layout.face_size, g = layout.gutter;
  double worst = 0.0;
  for (CubeFace f : kAllCubeFaces) {
    const glm::ivec2 o = layout.inner_origin(f);
    for (int j = -g; j < n + g; ++j)
      for (int i = -g; i < n + g; ++i) {
        const glm::vec3 want = field(face_direction(f, glm::dvec2((i + 0.5) / n, (j + 0.5) / n)));
        const uint8_t* p = atlas.pixel(o.x + i, o.y + j);
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(p[k]) - double(want[k])));
      }
  }
  return worst;
}

using testing::noise_faces;

TEST(EdgeNeighbour, MatchesTheGlTable) {
  // Spot checks read off the table by hand: +X at s = 1 has sc = -rz = 1, so z = -1: face -Z, whose
  // sc = -rx = -1 there (s = 0), t along -ry on both (not reversed).
  EdgeNeighbour n = edge_neighbour(CubeFace::PosX, FaceEdge::SMax);
  EXPECT_EQ(n.face, CubeFace::NegZ);
  EXPECT_EQ(n.edge, FaceEdge::SMin);
  EXPECT_FALSE(n.reversed);
  // +X at t = 0: tc = -ry = -1, y = 1: face +Y; there sc = rx = 1 (s = 1), along = t of +X runs
  // with -rz... which is s on +Y's s = 1 edge running with +rz = t of +Y: reversed.
  n = edge_neighbour(CubeFace::PosX, FaceEdge::TMin);
  EXPECT_EQ(n.face, CubeFace::PosY);
  EXPECT_EQ(n.edge, FaceEdge::SMax);
  EXPECT_TRUE(n.reversed);
  // +Z at t = 1: tc = -ry = 1, y = -1: face -Y at tc = -rz = -1 (t = 0), s = rx on both.
  n = edge_neighbour(CubeFace::PosZ, FaceEdge::TMax);
  EXPECT_EQ(n.face, CubeFace::NegY);
  EXPECT_EQ(n.edge, FaceEdge::TMin);
  EXPECT_FALSE(n.reversed);
}

TEST(EdgeNeighbour, IsSymmetricAndCoversTwelveEdges) {
  int pairs = 0;
  for (CubeFace f : kAllCubeFaces)
    for (int e = 0; e < 4; ++e) {
      const EdgeNeighbour n = edge_neighbour(f, static_cast<FaceEdge>(e));
      EXPECT_NE(n.face, f);
      EXPECT_NE(face_axis(n.face), face_axis(f));  // never the opposite face
      const EdgeNeighbour back = edge_neighbour(n.face, n.edge);
      EXPECT_EQ(back.face, f);
      EXPECT_EQ(back.edge, static_cast<FaceEdge>(e));
      EXPECT_EQ(back.reversed, n.reversed);
      ++pairs;
    }
  EXPECT_EQ(pairs, 24);  // 12 cube edges, seen from both sides
}

// The literal rule: every gutter texel is the face sample at its centre's direction past the edge.
TEST(AtlasImage, EveryGutterTexelIsTheSampleAtItsDirection) {
  for (AtlasArrangement arrangement :
       {AtlasArrangement::Grid3x2, AtlasArrangement::Strip6x1, AtlasArrangement::HorizontalCross}) {
    const AtlasLayout layout{.face_size = 16, .gutter = 3, .arrangement = arrangement};
    const CubeFaces faces = noise_faces(16, 7);
    Image atlas;
    ASSERT_TRUE(build_atlas_image(faces, layout, atlas).ok());
    ASSERT_EQ(atlas.width, layout.width());
    ASSERT_EQ(atlas.height, layout.height());
    for (CubeFace f : kAllCubeFaces) {
      const glm::ivec2 o = layout.inner_origin(f);
      for (int j = -3; j < 19; ++j)
        for (int i = -3; i < 19; ++i) {
          const uint8_t* p = atlas.pixel(o.x + i, o.y + j);
          if (i >= 0 && i < 16 && j >= 0 && j < 16) {
            ASSERT_EQ(0, std::memcmp(p, faces[static_cast<size_t>(face_index(f))].pixel(i, j), 4));
            continue;
          }
          const glm::dvec3 d = face_direction(f, glm::dvec2((i + 0.5) / 16, (j + 0.5) / 16));
          const CubeFace g = select_face(d);
          ASSERT_NE(g, f);
          const glm::dvec2 st = face_st(g, d);
          const glm::vec4 want = sample_bilinear(faces[static_cast<size_t>(face_index(g))], float(st.x), float(st.y));
          for (int k = 0; k < 4; ++k) ASSERT_NEAR(p[k], want[k], 0.51) << face_name(f) << " gutter " << i << "," << j;
        }
    }
  }
}

// Independent of the rule's code: against a smooth field, every gutter texel (corners included) is
// within interpolation error of the field at its direction. A gutter copied from the wrong face or
// turned the wrong way is off by tens of levels.
TEST(AtlasImage, GuttersContinueTheEnvironmentAcrossEveryEdge) {
  const AtlasLayout layout{.face_size = 32, .gutter = 4};
  Image atlas;
  ASSERT_TRUE(build_atlas_image(field_faces(32), layout, atlas).ok());
  EXPECT_LT(worst_field_error(atlas, layout), 2.0);
}

// A marker texel on the neighbour's edge appears in our gutter where the neighbour table puts it.
TEST(AtlasImage, MarkerAcrossAnEdgeLandsWhereTheTableSays) {
  const int n = 16, g = 2;
  const AtlasLayout layout{.face_size = n, .gutter = g};
  for (CubeFace f : kAllCubeFaces)
    for (int e = 0; e < 4; ++e) {
      const EdgeNeighbour nb = edge_neighbour(f, static_cast<FaceEdge>(e));
      CubeFaces faces = field_faces(n);
      for (Image& img : faces)
        for (size_t b = 0; b < img.rgba.size(); b += 4) img.rgba[b] = img.rgba[b + 1] = img.rgba[b + 2] = 0;
      // Mark a 2x2 block on the neighbour's edge, at along = 5/16..7/16 (texels 5 and 6).
      const int along = 5;
      for (int a = along; a < along + 2; ++a)
        for (int depth = 0; depth < 2; ++depth) {
          int x = 0, y = 0;
          switch (nb.edge) {
            case FaceEdge::SMin: x = depth, y = a; break;
            case FaceEdge::SMax: x = n - 1 - depth, y = a; break;
            case FaceEdge::TMin: x = a, y = depth; break;
            case FaceEdge::TMax: x = a, y = n - 1 - depth; break;
          }
          faces[static_cast<size_t>(face_index(nb.face))].pixel(x, y)[0] = 255;
        }
      Image atlas;
      ASSERT_TRUE(build_atlas_image(faces, layout, atlas).ok());
      // Our first gutter texel row along edge e, at the mirrored position if reversed.
      const int ours = nb.reversed ? n - 1 - along : along;
      const int ours2 = nb.reversed ? n - 2 - along : along + 1;
      const glm::ivec2 o = layout.inner_origin(f);
      auto gutter_red = [&](int a) {
        switch (static_cast<FaceEdge>(e)) {
          case FaceEdge::SMin: return atlas.pixel(o.x - 1, o.y + a)[0];
          case FaceEdge::SMax: return atlas.pixel(o.x + n, o.y + a)[0];
          case FaceEdge::TMin: return atlas.pixel(o.x + a, o.y - 1)[0];
          case FaceEdge::TMax: return atlas.pixel(o.x + a, o.y + n)[0];
        }
        return uint8_t{0};
      };
      EXPECT_GT(gutter_red(ours), 200) << face_name(f) << " edge " << e;
      EXPECT_GT(gutter_red(ours2), 200) << face_name(f) << " edge " << e;
      // ... and nowhere far from it along the edge.
      EXPECT_EQ(gutter_red(nb.reversed ? 2 : n - 3), 0) << face_name(f) << " edge " << e;
    }
}

// Bilinear lookups of the atlas (as GL_LINEAR does) at points just inside a face edge read the gutter;
// with gutters they follow the field. Without them they would bleed from the neighbouring cell, so an
// atlas without gutters is refused (AtlasLayout::kMinGutter).
TEST(AtlasImage, BilinearAcrossFaceEdgesIsSeamless) {
  const int n = 32;
  const CubeFaces faces = field_faces(n);
  auto worst_edge_error = [&](int gutter) {
    const AtlasLayout layout{.face_size = n, .gutter = gutter};
    Image atlas;
    EXPECT_TRUE(build_atlas_image(faces, layout, atlas).ok());
    double worst = 0.0;
    for (CubeFace f : kAllCubeFaces)
      for (int k = 0; k <= 64; ++k) {
        const double a = k / 64.0;
        // A quarter texel inside each edge: bilinear reaches across the edge here.
        const double in = 0.25 / n;
        for (glm::dvec2 st : {glm::dvec2(in, a), glm::dvec2(1 - in, a), glm::dvec2(a, in), glm::dvec2(a, 1 - in)}) {
          const glm::vec2 uv = layout.atlas_uv(f, glm::vec2(st));
          const glm::vec4 got = sample_bilinear(atlas, uv.x, uv.y);
          const glm::vec3 want = field(face_direction(f, st));
          for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(got[c]) - double(want[c])));
        }
      }
    return worst;
  };
  EXPECT_LT(worst_edge_error(2), 2.5);
  EXPECT_LT(worst_edge_error(1), 2.5) << "one texel is all a bilinear lookup reaches";
  Image atlas;
  EXPECT_FALSE(build_atlas_image(faces, AtlasLayout{.face_size = n, .gutter = 0}, atlas).ok());
}

TEST(AtlasMips, LevelsKeepTheirGutters) {
  const AtlasLayout layout{.face_size = 32, .gutter = 4};
  EXPECT_EQ(exact_atlas_levels(layout), 3);  // gutters 4, 2, 1
  Result<std::vector<Image>> chain = build_atlas_mip_chain(field_faces(32), layout, false);
  ASSERT_TRUE(chain.ok()) << chain.error().message;
  ASSERT_EQ(chain->size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const AtlasLayout lk = atlas_level_layout(layout, k);
    const Image& level = chain.value()[static_cast<size_t>(k)];
    EXPECT_EQ(level.width, layout.width() >> k);
    EXPECT_EQ(level.height, layout.height() >> k);
    // Box filtering a smooth field stays close to it at coarser levels (the field bends more per texel).
    EXPECT_LT(worst_field_error(level, lk), 2.0 + 3.0 * k) << "level " << k;
  }
}

TEST(AtlasMips, CompleteChainReachesOneTexel) {
  const AtlasLayout layout{.face_size = 16, .gutter = 2};
  Result<std::vector<Image>> chain = build_atlas_mip_chain(field_faces(16), layout, true);
  ASSERT_TRUE(chain.ok());
  const Image& last = chain->back();
  EXPECT_EQ(last.width, 1);
  EXPECT_EQ(last.height, 1);
  for (size_t k = 1; k < chain->size(); ++k) {
    EXPECT_EQ(chain.value()[k].width, std::max(1, layout.width() >> k));
    EXPECT_EQ(chain.value()[k].height, std::max(1, layout.height() >> k));
  }
}

// The gutter of a mipmapped atlas: wide enough for exact levels down to faces of 16 texels, a power of
// two, never below the one asked for, within the layout's bounds.
TEST(AtlasMips, MipmappedGutterReachesFacesOfSixteen) {
  struct Case {
    int face_size, gutter, want_gutter, want_last_face;
  };
  for (const Case c : {Case{256, 2, 16, 16}, Case{512, 2, 32, 16}, Case{128, 2, 8, 16}, Case{1024, 2, 64, 16},
                       Case{2048, 2, 64, 32},  // past the largest gutter
                       Case{256, 64, 64, 4},   // an asked gutter of N/4 reaches faces of 4
                       Case{256, 20, 32, 8},   // rounded up to a power of two
                       Case{48, 2, 4, 12},     // the first level at or under 16 texels
                       Case{24, 2, 2, 12},     // 24 -> 12: the default suffices
                       Case{100, 2, 4, 25},    // 25 does not halve: the chain ends there
                       Case{8, 2, 2, 4}, Case{2, 2, 2, 1}, Case{1, 2, 1, 1}}) {
    SCOPED_TRACE(std::to_string(c.face_size) + "/" + std::to_string(c.gutter));
    const int g = mipmapped_gutter(c.face_size, std::min(c.gutter, c.face_size));
    EXPECT_EQ(g, c.want_gutter);
    const AtlasLayout layout{.face_size = c.face_size, .gutter = g};
    ASSERT_TRUE(layout.validate().ok());
    EXPECT_EQ(atlas_level_layout(layout, exact_atlas_levels(layout) - 1).face_size, c.want_last_face);
  }
}

TEST(AtlasImage, RejectsMismatchedFaces) {
  CubeFaces faces = field_faces(16);
  Image atlas;
  EXPECT_FALSE(build_atlas_image(faces, AtlasLayout{.face_size = 32, .gutter = 2}, atlas).ok());
  faces[3] = Image(16, 8);
  Status s = build_atlas_image(faces, AtlasLayout{.face_size = 16, .gutter = 2}, atlas);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("-Y"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace envmap::gl
