// Layouts are checked two ways: against layout images composed here by hand from the documented
// diagrams (so the library's table is not checked against itself), with faces that say by colour which
// face they are and by a marker how they are turned; and, for the crosses, by folding: a layout of
// direction-encoded faces must be continuous across every edge between two of its cells, which holds
// only for a true unfolding of the cube with the faces turned the right way.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "io/cube_layout.h"
#include "io_test_support.h"

namespace envmap::io {
namespace {

using namespace testing;

constexpr int N = 8;

struct HandCell {
  int face, column, row;
  bool half_turn;
};

// Paints the face into its cell, turned by a half when asked: cell texel (N-1-i, N-1-j) = face (i, j).
Image compose_by_hand(const FaceImages& faces, int columns, int rows, const std::vector<HandCell>& cells) {
  Image out(columns * N, rows * N);
  for (const HandCell& c : cells)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        const int x = c.half_turn ? N - 1 - i : i, y = c.half_turn ? N - 1 - j : j;
        std::memcpy(out.pixel(c.column * N + x, c.row * N + y), faces[static_cast<size_t>(c.face)].pixel(i, j), 4);
      }
  return out;
}

// Face indices: 0 +X, 1 -X, 2 +Y, 3 -Y, 4 +Z, 5 -Z.
Image hand_horizontal_cross(const FaceImages& f) {
  return compose_by_hand(
      f, 4, 3,
      {{2, 1, 0, false}, {1, 0, 1, false}, {4, 1, 1, false}, {0, 2, 1, false}, {5, 3, 1, false}, {3, 1, 2, false}});
}
Image hand_vertical_cross(const FaceImages& f) {
  return compose_by_hand(
      f, 3, 4,
      {{2, 1, 0, false}, {1, 0, 1, false}, {4, 1, 1, false}, {0, 2, 1, false}, {3, 1, 2, false}, {5, 1, 3, true}});
}
// The strip and the grid follow one documented rule: the faces in face_index order, row by row, none
// turned. The rule written out once, for both (6 x 1 and 3 x 2), still without the library's table.
Image hand_in_face_order(const FaceImages& f, int columns, int rows) {
  std::vector<HandCell> cells;
  for (int face = 0; face < 6; ++face) cells.push_back({face, face % columns, face / columns, false});
  return compose_by_hand(f, columns, rows, cells);
}
Image hand_strip(const FaceImages& f) { return hand_in_face_order(f, 6, 1); }
Image hand_grid(const FaceImages& f) { return hand_in_face_order(f, 3, 2); }

void expect_faces(const Result<FaceImages>& got, const FaceImages& want) {
  ASSERT_TRUE(got.ok()) << got.error().message;
  for (CubeFace f : kAllCubeFaces)
    EXPECT_TRUE(same_image(got.value()[static_cast<size_t>(face_index(f))], want[static_cast<size_t>(face_index(f))]))
        << "face " << face_name(f) << " is the wrong face or turned";
}

TEST(CubeLayout, ExtractsEveryLayoutWithItsDocumentedOrientation) {
  const FaceImages faces = marked_faces(N);
  struct Case {
    CubeLayout layout;
    Image image;
  };
  for (const Case& c : {Case{CubeLayout::HorizontalCross, hand_horizontal_cross(faces)},
                        Case{CubeLayout::VerticalCross, hand_vertical_cross(faces)},
                        Case{CubeLayout::Strip6x1, hand_strip(faces)}, Case{CubeLayout::Grid3x2, hand_grid(faces)}}) {
    SCOPED_TRACE(std::string(layout_name(c.layout)));
    expect_faces(faces_from_layout(c.image, c.layout), faces);
    expect_faces(faces_from_layout(c.image, CubeLayout::Auto), faces);  // detected from the aspect ratio
    Result<Image> composed = layout_from_faces(faces, c.layout);
    ASSERT_TRUE(composed.ok());
    // The inverse agrees with the hand-made layout on every cell it fills (empty cells are black).
    Result<FaceImages> again = faces_from_layout(composed.value(), c.layout);
    expect_faces(again, faces);
  }
}

TEST(CubeLayout, CrossesFoldIntoTheCubeWithoutSeams) {
  constexpr int n = 16;
  const double texel_deg = 90.0 / n;
  for (CubeLayout layout : {CubeLayout::HorizontalCross, CubeLayout::VerticalCross}) {
    SCOPED_TRACE(std::string(layout_name(layout)));
    Result<Image> img = layout_from_faces(direction_faces(n), layout);
    ASSERT_TRUE(img.ok());
    const LayoutGrid grid = layout_grid(layout);
    auto used = [&](int x, int y) {
      return img->pixel(x, y)[3] == 255 && (img->pixel(x, y)[0] | img->pixel(x, y)[1] | img->pixel(x, y)[2]) != 0;
    };
    int seams = 0;
    for (int y = 0; y < grid.rows * n; ++y)
      for (int x = 0; x < grid.columns * n; ++x) {
        if (!used(x, y)) continue;
        // Neighbours to the right and below that lie in another cell: a cube edge if the fold is right.
        if (x + 1 < grid.columns * n && (x + 1) % n == 0 && used(x + 1, y)) {
          EXPECT_LT(angle_deg(get_direction(img.value(), x, y), get_direction(img.value(), x + 1, y)), 1.5 * texel_deg)
              << "at " << x << "," << y;
          ++seams;
        }
        if (y + 1 < grid.rows * n && (y + 1) % n == 0 && used(x, y + 1)) {
          EXPECT_LT(angle_deg(get_direction(img.value(), x, y), get_direction(img.value(), x, y + 1)), 1.5 * texel_deg)
              << "at " << x << "," << y;
          ++seams;
        }
      }
    EXPECT_EQ(seams, 5 * n);  // a cross has five inner edges
    // Anchors: +Z in the middle of the cross row, +Y above it, +X to its right.
    EXPECT_LT(angle_deg(get_direction(img.value(), n + n / 2, n + n / 2), {0, 0, 1}), texel_deg);
    EXPECT_LT(angle_deg(get_direction(img.value(), n + n / 2, n / 2), {0, 1, 0}), texel_deg);
    EXPECT_LT(angle_deg(get_direction(img.value(), 2 * n + n / 2, n + n / 2), {1, 0, 0}), texel_deg);
  }
}

TEST(CubeLayout, DetectsLayoutsFromTheAspectRatio) {
  EXPECT_EQ(detect_cube_layout(400, 300).value(), CubeLayout::HorizontalCross);
  EXPECT_EQ(detect_cube_layout(300, 400).value(), CubeLayout::VerticalCross);
  EXPECT_EQ(detect_cube_layout(600, 100).value(), CubeLayout::Strip6x1);
  EXPECT_EQ(detect_cube_layout(300, 200).value(), CubeLayout::Grid3x2);
  Result<CubeLayout> square = detect_cube_layout(256, 256);
  ASSERT_FALSE(square.ok());
  EXPECT_NE(square.error().message.find("256x256"), std::string::npos) << square.error().message;
  Result<CubeLayout> panorama = detect_cube_layout(512, 256);
  ASSERT_FALSE(panorama.ok());
  EXPECT_NE(panorama.error().message.find("equirectangular"), std::string::npos) << panorama.error().message;
  EXPECT_FALSE(detect_cube_layout(0, 0).ok());
  EXPECT_FALSE(detect_cube_layout(-4, -3).ok());
  // Near INT_MAX the ratio test would overflow 32-bit products.
  EXPECT_EQ(detect_cube_layout(2147483644, 1610612733).value(), CubeLayout::HorizontalCross);
  EXPECT_FALSE(detect_cube_layout(2147483644, 1610612734).ok());
}

TEST(CubeLayout, RefusesImagesThatDoNotFitTheNamedLayout) {
  Result<FaceImages> r = faces_from_layout(Image(100, 75), CubeLayout::Strip6x1);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("100x75"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("strip-6x1"), std::string::npos) << r.error().message;
  EXPECT_FALSE(faces_from_layout(Image(10, 7), CubeLayout::HorizontalCross).ok());  // 4:3 not exact
  EXPECT_FALSE(faces_from_layout(Image(3, 3), CubeLayout::HorizontalCross).ok());   // N would be 0
  EXPECT_FALSE(faces_from_layout(Image(), CubeLayout::Auto).ok());
  Image inconsistent(8, 6);
  inconsistent.rgba.resize(10);
  EXPECT_FALSE(faces_from_layout(inconsistent, CubeLayout::Auto).ok());
}

TEST(CubeLayout, NamesRoundTrip) {
  for (CubeLayout l : {CubeLayout::Auto, CubeLayout::HorizontalCross, CubeLayout::VerticalCross, CubeLayout::Strip6x1,
                       CubeLayout::Grid3x2})
    EXPECT_EQ(parse_cube_layout(layout_name(l)).value(), l);
  Result<CubeLayout> bad = parse_cube_layout("cross");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("horizontal-cross"), std::string::npos);
}

TEST(CubeLayout, ComposingRefusesMismatchedFaces) {
  FaceImages faces = marked_faces(N);
  faces[3] = Image(N, N - 1);
  EXPECT_FALSE(layout_from_faces(faces, CubeLayout::Grid3x2).ok());
}

}  // namespace
}  // namespace envmap::io
