#include "geometry/atlas_layout.h"

#include <set>
#include <utility>

#include <gtest/gtest.h>

namespace envmap {
namespace {

TEST(AtlasLayout, DefaultIsThreeByTwo) {
  const AtlasLayout layout;
  EXPECT_EQ(layout.arrangement, AtlasArrangement::Grid3x2);
  EXPECT_EQ(layout.width(), 3 * (512 + 4));
  EXPECT_EQ(layout.height(), 2 * (512 + 4));
  EXPECT_EQ(layout.cell_of(CubeFace::PosX), glm::ivec2(0, 0));
  EXPECT_EQ(layout.cell_of(CubeFace::PosY), glm::ivec2(2, 0));
  EXPECT_EQ(layout.cell_of(CubeFace::NegY), glm::ivec2(0, 1));
  EXPECT_EQ(layout.cell_of(CubeFace::NegZ), glm::ivec2(2, 1));
  EXPECT_EQ(layout.inner_origin(CubeFace::PosZ), glm::ivec2(516 + 2, 516 + 2));
}

TEST(AtlasLayout, EveryArrangementPlacesSixDistinctCells) {
  for (AtlasArrangement a :
       {AtlasArrangement::Grid3x2, AtlasArrangement::Strip6x1, AtlasArrangement::HorizontalCross}) {
    AtlasLayout layout;
    layout.arrangement = a;
    layout.face_size = 64;
    layout.gutter = 3;
    std::set<std::pair<int, int>> cells;
    for (CubeFace f : kAllCubeFaces) {
      const glm::ivec2 c = layout.cell_of(f);
      EXPECT_GE(c.x, 0);
      EXPECT_GE(c.y, 0);
      EXPECT_LT(c.x, layout.grid_cells().x);
      EXPECT_LT(c.y, layout.grid_cells().y);
      cells.insert({c.x, c.y});
    }
    EXPECT_EQ(cells.size(), 6u) << arrangement_name(a);
  }
}

TEST(AtlasLayout, CrossHasTheUsualShape) {
  AtlasLayout layout;
  layout.arrangement = AtlasArrangement::HorizontalCross;
  EXPECT_EQ(layout.grid_cells(), glm::ivec2(4, 3));
  EXPECT_EQ(layout.cell_of(CubeFace::PosY), glm::ivec2(1, 0));
  EXPECT_EQ(layout.cell_of(CubeFace::NegX), glm::ivec2(0, 1));
  EXPECT_EQ(layout.cell_of(CubeFace::PosZ), glm::ivec2(1, 1));
  EXPECT_EQ(layout.cell_of(CubeFace::PosX), glm::ivec2(2, 1));
  EXPECT_EQ(layout.cell_of(CubeFace::NegZ), glm::ivec2(3, 1));
  EXPECT_EQ(layout.cell_of(CubeFace::NegY), glm::ivec2(1, 2));
}

TEST(AtlasLayout, UvMapsTheUnitSquareOntoTheInnerRectangle) {
  AtlasLayout layout;
  layout.face_size = 100;
  layout.gutter = 5;
  const glm::vec2 size(float(layout.width()), float(layout.height()));
  for (CubeFace f : kAllCubeFaces) {
    const glm::vec2 o(layout.inner_origin(f));
    const glm::vec2 near = layout.atlas_uv(f, glm::vec2(0.0f)) * size;
    EXPECT_NEAR(near.x, o.x, 1e-3f);
    EXPECT_NEAR(near.y, o.y, 1e-3f);
    const glm::vec2 far = layout.atlas_uv(f, glm::vec2(1.0f)) * size;
    EXPECT_NEAR(far.x, o.x + 100.0f, 1e-3f);
    EXPECT_NEAR(far.y, o.y + 100.0f, 1e-3f);
    const AtlasLayout::UvRect r = layout.inner_rect_uv(f);
    EXPECT_EQ(r.min, layout.atlas_uv(f, glm::vec2(0.0f)));
    EXPECT_EQ(r.max, layout.atlas_uv(f, glm::vec2(1.0f)));
  }
}

TEST(AtlasLayout, ValidateRejectsBadSizes) {
  AtlasLayout layout;
  layout.face_size = 0;
  EXPECT_FALSE(layout.validate());
  layout.face_size = AtlasLayout::kMaxFaceSize + 1;
  EXPECT_FALSE(layout.validate());
  layout.face_size = 16;
  layout.gutter = -1;
  EXPECT_FALSE(layout.validate());
  layout.gutter = 17;
  EXPECT_FALSE(layout.validate());
  layout.gutter = 4;
  EXPECT_TRUE(layout.validate());
  layout.gutter = 1;
  EXPECT_TRUE(layout.validate());
}

TEST(AtlasLayout, GutterZeroIsRefusedWithTheReason) {
  AtlasLayout layout;
  layout.gutter = 0;
  const Status s = layout.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("seam"), std::string::npos) << s.error().message;
}

TEST(AtlasLayout, ParseArrangement) {
  EXPECT_EQ(parse_arrangement("6x1").value(), AtlasArrangement::Strip6x1);
  EXPECT_EQ(parse_arrangement("cross").value(), AtlasArrangement::HorizontalCross);
  const Result<AtlasArrangement> bad = parse_arrangement("4x4");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("4x4"), std::string::npos);
}

}  // namespace
}  // namespace envmap
