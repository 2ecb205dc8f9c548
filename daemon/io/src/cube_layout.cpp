#include "io/cube_layout.h"

#include <array>
#include <cassert>
#include <cstddef>
#include <cstring>
#include <string>

#include "common/enum_names.h"
#include "geometry/cube_face.h"

namespace envmap::io {
namespace {

// Where face F sits in a layout, and whether it is stored turned by 180 degrees.
struct Cell {
  int column;
  int row;
  bool half_turn;
};
using CellTable = std::array<Cell, 6>;  // indexed by face_index

// The tables of the header's diagrams.
constexpr CellTable kHorizontalCross = {
    {{2, 1, false}, {0, 1, false}, {1, 0, false}, {1, 2, false}, {1, 1, false}, {3, 1, false}}};
constexpr CellTable kVerticalCross = {
    {{2, 1, false}, {0, 1, false}, {1, 0, false}, {1, 2, false}, {1, 1, false}, {1, 3, true}}};
constexpr CellTable kStrip6x1 = {
    {{0, 0, false}, {1, 0, false}, {2, 0, false}, {3, 0, false}, {4, 0, false}, {5, 0, false}}};
constexpr CellTable kGrid3x2 = {
    {{0, 0, false}, {1, 0, false}, {2, 0, false}, {0, 1, false}, {1, 1, false}, {2, 1, false}}};

const CellTable& cells(CubeLayout layout) {
  switch (layout) {
    case CubeLayout::HorizontalCross: return kHorizontalCross;
    case CubeLayout::VerticalCross: return kVerticalCross;
    case CubeLayout::Strip6x1: return kStrip6x1;
    case CubeLayout::Grid3x2: break;
    case CubeLayout::Auto: assert(false && "Auto has no cells"); break;
  }
  return kGrid3x2;
}

std::string dims(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// Copies one N x N face between a face image and its cell, turning it when the cell says so. A half
// turn maps face texel (i, j) to cell texel (N-1-i, N-1-j); it is its own inverse, so one routine
// serves both directions.
void copy_cell(const Image& src, int src_x0, int src_y0, Image& dst, int dst_x0, int dst_y0, int n, bool half_turn) {
  for (int j = 0; j < n; ++j) {
    if (!half_turn) {
      std::memcpy(dst.pixel(dst_x0, dst_y0 + j), src.pixel(src_x0, src_y0 + j), static_cast<size_t>(n) * 4);
      continue;
    }
    for (int i = 0; i < n; ++i)
      std::memcpy(dst.pixel(dst_x0 + n - 1 - i, dst_y0 + n - 1 - j), src.pixel(src_x0 + i, src_y0 + j), 4);
  }
}

}  // namespace

constexpr EnumName<CubeLayout> kCubeLayoutNames[] = {{CubeLayout::Auto, "auto"},
                                                     {CubeLayout::HorizontalCross, "horizontal-cross"},
                                                     {CubeLayout::VerticalCross, "vertical-cross"},
                                                     {CubeLayout::Strip6x1, "strip-6x1"},
                                                     {CubeLayout::Grid3x2, "grid-3x2"}};

std::string_view layout_name(CubeLayout layout) { return name_of(kCubeLayoutNames, layout, "?"); }

Result<CubeLayout> parse_cube_layout(std::string_view name) {
  return parse_name(kCubeLayoutNames, name, "cube layout");
}

LayoutGrid layout_grid(CubeLayout layout) {
  switch (layout) {
    case CubeLayout::HorizontalCross: return {4, 3};
    case CubeLayout::VerticalCross: return {3, 4};
    case CubeLayout::Strip6x1: return {6, 1};
    case CubeLayout::Grid3x2: return {3, 2};
    case CubeLayout::Auto: break;
  }
  assert(false && "Auto has no grid");
  return {1, 1};
}

Result<CubeLayout> detect_cube_layout(int width, int height) {
  if (width <= 0 || height <= 0) return Error{"image " + dims(width, height) + " is empty: no cube layout"};
  // 64-bit products: a hostile header near INT_MAX must not overflow the comparison.
  const int64_t w = width, h = height;
  if (3 * w == 4 * h) return CubeLayout::HorizontalCross;
  if (4 * w == 3 * h) return CubeLayout::VerticalCross;
  if (w == 6 * h) return CubeLayout::Strip6x1;
  if (2 * w == 3 * h) return CubeLayout::Grid3x2;
  std::string msg =
      "image " + dims(width, height) +
      ": its aspect ratio matches no cube layout (4:3 horizontal cross, 3:4 vertical cross, 6:1 strip, 3:2 grid)";
  if (w == 2 * h) msg += "; 2:1 is an equirectangular panorama: load it as one";
  return Error{msg};
}

Result<FaceImages> faces_from_layout(const Image& image, CubeLayout layout) {
  if (image.empty() || image.width < 0 || image.height < 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 4)
    return Error{"cube layout: image " + dims(image.width, image.height) + " is empty or inconsistent"};
  if (layout == CubeLayout::Auto) {
    Result<CubeLayout> detected = detect_cube_layout(image.width, image.height);
    if (!detected) return detected.error();
    layout = detected.value();
  }
  const LayoutGrid grid = layout_grid(layout);
  const int n = image.width / grid.columns;
  if (n < 1 || image.width != n * grid.columns || image.height != n * grid.rows)
    return Error{"image " + dims(image.width, image.height) + " is not a " + std::string(layout_name(layout)) +
                 " layout (" + std::to_string(grid.columns) + "N x " + std::to_string(grid.rows) + "N pixels)"};
  if (n > kMaxFaceSize)
    return Error{"image " + dims(image.width, image.height) + ": faces of " + std::to_string(n) +
                 " exceed the largest face, " + std::to_string(kMaxFaceSize)};
  FaceImages faces;
  const CellTable& table = cells(layout);
  for (size_t f = 0; f < faces.size(); ++f) {
    faces[f] = Image(n, n);
    const Cell& c = table[f];
    // Reading the cell into the face undoes the cell's turn (a half turn is its own inverse).
    copy_cell(image, c.column * n, c.row * n, faces[f], 0, 0, n, c.half_turn);
  }
  return faces;
}

Result<Image> layout_from_faces(const FaceImages& faces, CubeLayout layout) {
  assert(layout != CubeLayout::Auto);
  if (Status s = check_face_images(faces, {}); !s) return s.error();
  const LayoutGrid grid = layout_grid(layout);
  const int n = faces[0].width;
  Image out(grid.columns * n, grid.rows * n);
  for (size_t p = 3; p < out.rgba.size(); p += 4) out.rgba[p] = 255;  // empty cells: opaque black
  const CellTable& table = cells(layout);
  for (size_t f = 0; f < faces.size(); ++f) {
    const Cell& c = table[f];
    copy_cell(faces[f], 0, 0, out, c.column * n, c.row * n, n, c.half_turn);
  }
  return out;
}

}  // namespace envmap::io
