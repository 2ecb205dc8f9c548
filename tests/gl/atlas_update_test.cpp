// A face refresh of the atlas on the CPU: after some faces change, update_atlas_image (and, with mip
// levels, update_atlas_levels) gives exactly the atlas a fresh build of the new faces gives, for
// every subset of changed faces; the rectangles it reports cover every texel that changed, and for
// one face not much more than that face and the gutter texels it feeds.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "gl/atlas_image.h"
#include "gl/atlas_levels.h"
#include "noise_faces.h"

namespace envmap::gl {
namespace {

using testing::noise_faces;

// `base` with the faces in `changed` taken from `other`.
CubeFaces with_faces(const CubeFaces& base, const CubeFaces& other, FaceMask changed) {
  CubeFaces out = base;
  for (size_t i = 0; i < 6; ++i)
    if (changed.test(i)) out[i] = other[i];
  return out;
}

bool inside(const std::vector<AtlasRect>& rects, int x, int y) {
  for (const AtlasRect& r : rects)
    if (x >= r.x && x < r.x + r.width && y >= r.y && y < r.y + r.height) return true;
  return false;
}

// Every texel where `before` and `after` differ lies in one of the rectangles.
void expect_rects_cover_changes(const Image& before, const Image& after, const std::vector<AtlasRect>& rects,
                                const char* what) {
  ASSERT_EQ(before.width, after.width);
  ASSERT_EQ(before.height, after.height);
  int uncovered = 0;
  for (int y = 0; y < after.height; ++y)
    for (int x = 0; x < after.width; ++x)
      if (std::memcmp(before.pixel(x, y), after.pixel(x, y), 4) != 0 && !inside(rects, x, y)) ++uncovered;
  EXPECT_EQ(uncovered, 0) << what;
}

TEST(AtlasUpdate, EverySubsetOfChangedFacesEqualsAFreshBuild) {
  const int n = 12;
  const CubeFaces old_faces = noise_faces(n, 1), new_faces = noise_faces(n, 2);
  for (AtlasArrangement arrangement :
       {AtlasArrangement::Grid3x2, AtlasArrangement::Strip6x1, AtlasArrangement::HorizontalCross})
    for (int gutter : {1, 3}) {  // 0 is refused (atlas_layout.h)
      const AtlasLayout layout{.face_size = n, .gutter = gutter, .arrangement = arrangement};
      Image old_atlas;
      ASSERT_TRUE(build_atlas_image(old_faces, layout, old_atlas).ok());
      for (unsigned bits = 0; bits < 64; ++bits) {
        const FaceMask changed(bits);
        const CubeFaces faces = with_faces(old_faces, new_faces, changed);
        Image fresh, updated = old_atlas;
        ASSERT_TRUE(build_atlas_image(faces, layout, fresh).ok());
        ASSERT_TRUE(update_atlas_image(faces, layout, changed, updated).ok());
        ASSERT_EQ(updated.rgba, fresh.rgba)
            << arrangement_name(arrangement) << " gutter " << gutter << " mask " << changed;
        expect_rects_cover_changes(old_atlas, fresh, changed_atlas_rects(layout, changed), "rects");
      }
    }
}

TEST(AtlasUpdate, OneFaceTouchesItsRectangleAndTheGuttersItFeeds) {
  const int n = 64, g = 2;
  const AtlasLayout layout{.face_size = n, .gutter = g};
  for (CubeFace f : kAllCubeFaces) {
    const std::vector<AtlasRect> rects =
        changed_atlas_rects(layout, FaceMask().set(static_cast<size_t>(face_index(f))));
    long long area = 0;
    for (const AtlasRect& r : rects) area += static_cast<long long>(r.width) * r.height;
    // The face, plus at most one band along each of its four neighbours' edges.
    EXPECT_LE(area, static_cast<long long>(n) * n + 4LL * (n + 2 * g) * g) << face_name(f);
    EXPECT_GE(area, static_cast<long long>(n) * n + 4LL * n * g) << face_name(f);
    // Nothing of another face's own texels.
    for (CubeFace other : kAllCubeFaces) {
      if (other == f) continue;
      const glm::ivec2 o = layout.inner_origin(other);
      for (const AtlasRect& r : rects) {
        const bool overlaps = r.x < o.x + n && o.x < r.x + r.width && r.y < o.y + n && o.y < r.y + r.height;
        EXPECT_FALSE(overlaps) << face_name(f) << " rect reaches into " << face_name(other);
      }
    }
  }
  EXPECT_TRUE(changed_atlas_rects(layout, FaceMask()).empty());
}

TEST(AtlasUpdate, RefusesFacesOrAtlasThatDoNotFit) {
  const AtlasLayout layout{.face_size = 8, .gutter = 2};
  const CubeFaces faces = noise_faces(8, 3);
  Image atlas;
  ASSERT_TRUE(build_atlas_image(faces, layout, atlas).ok());
  const Image before = atlas;
  EXPECT_FALSE(update_atlas_image(noise_faces(16, 3), layout, FaceMask().set(), atlas).ok());
  CubeFaces bad = faces;
  bad[2] = Image(8, 4);
  EXPECT_FALSE(update_atlas_image(bad, layout, FaceMask().set(2), atlas).ok());
  Image small(4, 4);
  EXPECT_FALSE(update_atlas_image(faces, layout, FaceMask().set(0), small).ok());
  EXPECT_EQ(atlas.rgba, before.rgba) << "a refused update writes nothing";
}

// The levels kept for the texture: a fresh build equals build_atlas_mip_chain, and an update of any
// subset of faces equals a fresh build, level for level, with every changed texel in its level's rects.
TEST(AtlasLevelsUpdate, EqualsAFreshBuildAtEveryLevel) {
  const int n = 32;
  const AtlasLayout layout{.face_size = n, .gutter = 4};  // exact levels 0..2
  const CubeFaces old_faces = noise_faces(n, 4), new_faces = noise_faces(n, 5);
  for (AtlasMips mips : {AtlasMips::None, AtlasMips::Exact, AtlasMips::CompleteTo1x1}) {
    AtlasLevels old_levels;
    ASSERT_TRUE(build_atlas_levels(old_faces, layout, mips, old_levels).ok());
    if (mips != AtlasMips::None) {
      Result<std::vector<Image>> chain = build_atlas_mip_chain(old_faces, layout, mips == AtlasMips::CompleteTo1x1);
      ASSERT_TRUE(chain.ok());
      ASSERT_EQ(chain->size(), old_levels.images.size());
      for (size_t k = 0; k < chain->size(); ++k)
        EXPECT_EQ(chain.value()[k].rgba, old_levels.images[k].rgba) << "level " << k;
    } else {
      ASSERT_EQ(old_levels.images.size(), 1u);
    }
    for (unsigned bits : {0u, 1u, 4u, 5u, 18u, 42u, 63u}) {
      const FaceMask changed(bits);
      const CubeFaces faces = with_faces(old_faces, new_faces, changed);
      AtlasLevels fresh, updated = old_levels;
      ASSERT_TRUE(build_atlas_levels(faces, layout, mips, fresh).ok());
      Result<AtlasLevelRects> rects = update_atlas_levels(faces, changed, updated);
      ASSERT_TRUE(rects.ok()) << rects.error().message;
      ASSERT_EQ(rects->size(), fresh.images.size());
      ASSERT_EQ(updated.images.size(), fresh.images.size());
      for (size_t k = 0; k < fresh.images.size(); ++k) {
        ASSERT_EQ(updated.images[k].rgba, fresh.images[k].rgba) << "level " << k << " mask " << changed;
        expect_rects_cover_changes(old_levels.images[k], fresh.images[k], rects.value()[k], "level rects");
      }
      // The kept faces of the exact levels follow too, so that the next update starts right.
      for (size_t k = 0; k < fresh.level_faces.size(); ++k)
        for (size_t f = 0; f < 6; ++f) EXPECT_EQ(updated.level_faces[k][f].rgba, fresh.level_faces[k][f].rgba);
    }
  }
}

TEST(AtlasLevelsUpdate, RefusesLevelsNeverBuiltOrFacesOfAnotherSize) {
  AtlasLevels never;
  EXPECT_FALSE(update_atlas_levels(noise_faces(8, 6), FaceMask().set(), never).ok());
  AtlasLevels levels;
  ASSERT_TRUE(
      build_atlas_levels(noise_faces(8, 6), AtlasLayout{.face_size = 8, .gutter = 2}, AtlasMips::Exact, levels).ok());
  Result<AtlasLevelRects> r = update_atlas_levels(noise_faces(16, 6), FaceMask().set(1), levels);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("full build"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace envmap::gl
