// The OBJ loader: index forms, relative indices, polygons, de-duplication, computed normals, errors
// that name file and line, and hostile input that must never crash it.
#include "geometry/obj_loader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "geometry/mesh_builtin.h"

namespace envmap {
namespace {

Mesh load(std::string_view text) {
  Result<Mesh> r = load_obj_from_string(text, "model.obj");
  if (!r) {
    ADD_FAILURE() << r.error().message;
    return Mesh{};
  }
  return std::move(r).value();
}

std::string error_of(std::string_view text) {
  Result<Mesh> r = load_obj_from_string(text, "model.obj");
  return r ? std::string("ok") : r.error().message;
}

// The corners of every triangle as (position, normal) pairs, for comparing meshes whatever their
// vertex order.
std::vector<std::pair<glm::vec3, glm::vec3>> corners(const Mesh& m) {
  std::vector<std::pair<glm::vec3, glm::vec3>> out;
  for (uint32_t i : m.indices) out.emplace_back(m.positions[i], m.normals[i]);
  return out;
}

constexpr const char* kTriangleHeader =
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 0 1 0\n"
    "vt 0 0\n"
    "vt 1 0\n"
    "vt 0 1\n"
    "vn 0 0 1\n";

TEST(ObjLoader, ReadsEveryIndexForm) {
  const Mesh reference = load(std::string(kTriangleHeader) + "f 1//1 2//1 3//1\n");
  ASSERT_EQ(reference.triangle_count(), 1u);
  ASSERT_EQ(reference.vertex_count(), 3u);
  EXPECT_EQ(reference.positions[1], glm::vec3(1, 0, 0));
  EXPECT_EQ(reference.normals[2], glm::vec3(0, 0, 1));
  EXPECT_EQ(reference.indices, (std::vector<uint32_t>{0, 1, 2}));

  EXPECT_EQ(corners(load(std::string(kTriangleHeader) + "f 1/1/1 2/2/1 3/3/1\n")), corners(reference));
  // Without normals the computed one is the face normal, here the same +z.
  EXPECT_EQ(corners(load(std::string(kTriangleHeader) + "f 1 2 3\n")), corners(reference));
  EXPECT_EQ(corners(load(std::string(kTriangleHeader) + "f 1/1 2/2 3/3\n")), corners(reference));
}

TEST(ObjLoader, NegativeIndicesCountBackFromTheLastDefinition) {
  const Mesh positive = load(std::string(kTriangleHeader) + "f 1//1 2//1 3//1\n");
  EXPECT_EQ(corners(load(std::string(kTriangleHeader) + "f -3//-1 -2//-1 -1//-1\n")), corners(positive));
  EXPECT_EQ(corners(load(std::string(kTriangleHeader) + "f -3/-3/-1 2/-2/1 -1/3/-1\n")), corners(positive));
  // Relative to what is defined so far, not to the whole file.
  const Mesh later = load(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
      "v 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n");
  ASSERT_EQ(later.triangle_count(), 2u);
  EXPECT_EQ(later.positions[later.indices[0]], glm::vec3(0, 0, 0));
  EXPECT_EQ(later.positions[later.indices[3]], glm::vec3(5, 5, 5));
}

TEST(ObjLoader, FanTriangulatesPolygons) {
  const Mesh quad = load("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  ASSERT_EQ(quad.triangle_count(), 2u);
  EXPECT_EQ(quad.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  const Mesh pentagon = load("v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nf 1 2 3 4 5\n");
  ASSERT_EQ(pentagon.triangle_count(), 3u);
  EXPECT_EQ(pentagon.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  for (const glm::vec3& n : pentagon.normals) EXPECT_NEAR(glm::length(n - glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
}

TEST(ObjLoader, DeduplicatesByPositionAndNormal) {
  // A cube with one normal per face: 8 positions, 6 normals, 24 distinct (v, vn) corners.
  const std::string cube =
      "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
      "vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 0 1 0\nvn -1 0 0\nvn 1 0 0\n"
      "f 1//1 4//1 3//1 2//1\nf 5//2 6//2 7//2 8//2\nf 1//3 2//3 6//3 5//3\n"
      "f 4//4 8//4 7//4 3//4\nf 1//5 5//5 8//5 4//5\nf 2//6 3//6 7//6 6//6\n";
  const Mesh mesh = load(cube);
  EXPECT_EQ(mesh.triangle_count(), 12u);
  EXPECT_EQ(mesh.vertex_count(), 24u);
  EXPECT_TRUE(validate_mesh(mesh).ok());

  // Corners that agree on both indices become one vertex; unreferenced positions are dropped.
  const Mesh shared =
      load("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 9 9 9\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n");
  EXPECT_EQ(shared.vertex_count(), 4u);
  EXPECT_EQ(std::count(shared.positions.begin(), shared.positions.end(), glm::vec3(9, 9, 9)), 0);

  // A position used with and without a normal is two vertices.
  const Mesh mixed = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 1 0 0\nf 1//1 2//1 3//1\nf 1 3 4\n");
  EXPECT_EQ(mixed.vertex_count(), 6u);
}

TEST(ObjLoader, ComputesAreaWeightedSmoothNormals) {
  // Vertex 1 (the origin) is shared by a large triangle in the z = 0 plane (area 2, normal +z) and a
  // small one in the x = 0 plane (area 0.5, normal +x): the smooth normal leans 4:1 towards +z.
  const Mesh mesh = load(
      "v 0 0 0\nv 2 0 0\nv 0 2 0\nv 0 0 1\nv 0 1 0\n"
      "f 1 2 3\n"
      "f 1 5 4\n");
  ASSERT_EQ(mesh.vertex_count(), 5u);
  const auto origin = std::find(mesh.positions.begin(), mesh.positions.end(), glm::vec3(0, 0, 0));
  ASSERT_NE(origin, mesh.positions.end());
  const glm::vec3 n = mesh.normals[static_cast<size_t>(origin - mesh.positions.begin())];
  const glm::vec3 expected = glm::normalize(glm::vec3(1.0f, 0.0f, 4.0f));
  EXPECT_NEAR(glm::length(n - expected), 0.0f, 1e-6f);
  for (const glm::vec3& normal : mesh.normals) EXPECT_NEAR(glm::length(normal), 1.0f, 1e-6f);
}

TEST(ObjLoader, SmoothNormalsOfAClosedMeshPointOutwards) {
  // An icosphere written without normals comes back with normals close to the radial direction.
  const Mesh sphere = make_icosphere({.level = 3}).value();
  std::string text;
  char line[96];
  for (const glm::vec3& p : sphere.positions) {
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", static_cast<double>(p.x), static_cast<double>(p.y),
                  static_cast<double>(p.z));
    text += line;
  }
  for (size_t t = 0; t < sphere.triangle_count(); ++t) {
    std::snprintf(line, sizeof line, "f %u %u %u\n", sphere.indices[3 * t] + 1, sphere.indices[3 * t + 1] + 1,
                  sphere.indices[3 * t + 2] + 1);
    text += line;
  }
  const Mesh loaded = load(text);
  ASSERT_EQ(loaded.vertex_count(), sphere.vertex_count());
  ASSERT_EQ(loaded.indices, sphere.indices);  // vertices come out in file order
  for (size_t v = 0; v < loaded.vertex_count(); ++v) {
    EXPECT_EQ(loaded.positions[v], sphere.positions[v]);
    EXPECT_GT(glm::dot(loaded.normals[v], sphere.normals[v]), 0.999f) << "vertex " << v;
  }
}

TEST(ObjLoader, SkipsCommentsBlankLinesAndOtherStatements) {
  const Mesh mesh = load(
      "# exported by hand\r\n"
      "mtllib scene.mtl\r\n"
      "o Triangle\r\n"
      "\r\n"
      "g group one\r\n"
      "   \t \r\n"
      "v 0 0 0   # trailing comment\r\n"
      "v\t1 0 0\r\n"
      "v 0 1 0 1.0\r\n"         // with w
      "v 0 0 1 0.5 0.25 1\r\n"  // with vertex colours
      "vt 0.5 0.5\r\n"
      "vp 0.1 0.2\r\n"
      "vn 0 0 1\r\n"
      "usemtl shiny\r\n"
      "s off\r\n"
      "l 1 2\r\n"
      "f 1//1 2//1 3//1\r\n"
      "f 1 2 4");  // no final newline
  EXPECT_EQ(mesh.triangle_count(), 2u);
  // (v, vn) pairs: three with normal 1, three without.
  EXPECT_EQ(mesh.vertex_count(), 6u);
}

TEST(ObjLoader, ReadsNumbersInEveryUsualSpelling) {
  const Mesh ok = load("v -1.5e+0 +2.25 .5\nv 1. -0 1e-50\nv 0 0 1\nf 1 2 3\n");
  ASSERT_EQ(ok.vertex_count(), 3u);
  EXPECT_EQ(ok.positions[0], glm::vec3(-1.5f, 2.25f, 0.5f));
  EXPECT_EQ(ok.positions[1], glm::vec3(1.0f, 0.0f, 0.0f));  // 1e-50 underflows to zero, like strtof
}

TEST(ObjLoader, ErrorsNameFileAndLine) {
  const std::string eight_vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 0\nv 1 0 1\nv 0 1 1\nv 1 1 1\n";
  struct Case {
    std::string obj;
    const char* error;
  };
  const Case cases[] = {
      {eight_vertices + "# comment\n\nvn 0 0 1\nf 1 2 9\n",
       "model.obj:12: face index 9 out of range (8 vertices so far)"},
      {eight_vertices + "f 1 -9 3\n", "model.obj:9: face index -9 out of range (8 vertices so far)"},
      {eight_vertices + "f 1 0 3\n", "model.obj:9: face index 0 is invalid (OBJ indices start at 1)"},
      {eight_vertices + "vn 0 0 1\nf 1//1 2//2 3//1\n", "model.obj:10: normal index 2 out of range (1 normals so far)"},
      {"v 0 0 0\nv 1 0 0\nv 1 2\n", "model.obj:3: expected 3 numbers after 'v' (got 2)"},
      {"v 0 0 0 1 1\n", "model.obj:1: expected 3 numbers after 'v' (got 5)"},
      {"v\n", "model.obj:1: expected 3 numbers after 'v' (got 0)"},
      {"vn 0 1\n", "model.obj:1: expected 3 numbers after 'vn' (got 2)"},
      {"vn 0 1 0 0\n", "model.obj:1: expected 3 numbers after 'vn' (got 4)"},
      {"v 1 nan 2\n", "model.obj:1: non-finite number 'nan' after 'v'"},
      {"\nvn inf 0 0\n", "model.obj:2: non-finite number 'inf' after 'vn'"},
      {"v 1 abc 2\n", "model.obj:1: 'abc' after 'v' is not a number"},
      {"v 1 0x0 2\n", "model.obj:1: '0x0' after 'v' is not a number"},
      {"v 1 2 3e\n", "model.obj:1: '3e' after 'v' is not a number"},
      {"v 1 1e50 2\n", "model.obj:1: number '1e50' is out of float range"},
      {"vn 0 0 0\n", "model.obj:1: 'vn' is the zero vector"},
      {"vn 1e-30 0 0\n", "model.obj:1: 'vn' cannot be normalised in float"},
      {eight_vertices + "f 1 2\n", "model.obj:9: face has 2 corners, needs at least 3"},
      {eight_vertices + "f 1\n", "model.obj:9: face has 1 corner, needs at least 3"},
      {"f\n", "model.obj:1: face has 0 corners, needs at least 3"},
      {eight_vertices + "f 1/1/1/1 2 3\n", "model.obj:9: face corner '1/1/1/1' has more than three parts"},
      {eight_vertices + "f 1/ 2 3\n", "model.obj:9: face corner '1/' has an empty texture index"},
      {eight_vertices + "f 1// 2 3\n", "model.obj:9: face corner '1//' has an empty normal index"},
      {eight_vertices + "f /1 2 3\n", "model.obj:9: face corner '/1' has no vertex index"},
      {eight_vertices + "f 1.5 2 3\n", "model.obj:9: face index '1.5' is not an integer"},
      {eight_vertices + "f 1/x 2 3\n", "model.obj:9: texture index 'x' is not an integer"},
      {eight_vertices + "f 1 2 99999999999999999999999\n",
       "model.obj:9: face index '99999999999999999999999' is out of range"},
      {eight_vertices + "f 1 2 -9223372036854775808\n",
       "model.obj:9: face index -9223372036854775808 out of range (8 vertices so far)"},
      // Faces may only use vertices defined above them.
      {"v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", "model.obj:3: face index 3 out of range (2 vertices so far)"},
  };
  for (const Case& c : cases) EXPECT_EQ(error_of(c.obj), c.error) << c.obj;
}

TEST(ObjLoader, ErrorsForTheWholeFile) {
  EXPECT_EQ(error_of(""), "model.obj: no faces");
  EXPECT_EQ(error_of("# only a comment\nv 0 0 0\n"), "model.obj: no faces");
  // A vertex whose only faces have zero area has no normal to compute: named with its face's line.
  EXPECT_EQ(error_of("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 4//1\nf 1 2 3\n"),
            "model.obj:7: vertex 1 has no normal and the faces without normals around it have zero area");
}

TEST(ObjLoader, MessagesShowHostileTokensSafely) {
  const std::string message = error_of("v 1 2 \x01\x7f" + std::string(100, 'z') + "\n");
  EXPECT_EQ(message, "model.obj:1: '??" + std::string(30, 'z') + "...' after 'v' is not a number");
}

TEST(ObjLoader, LoadsFromAFile) {
  const std::filesystem::path dir = std::filesystem::path(ENVMAP_TEST_OUTPUT_DIR) / "obj_loader_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "triangle.obj").string();
  {
    std::ofstream out(path, std::ios::binary);
    out << kTriangleHeader << "f 1//1 2//1 3//1\n";
  }
  Result<Mesh> mesh = load_obj(path);
  ASSERT_TRUE(mesh) << mesh.error().message;
  EXPECT_EQ(mesh->triangle_count(), 1u);

  {
    std::ofstream out(path, std::ios::binary);
    out << "v 0 0 0\nf 1 1 2\n";
  }
  Result<Mesh> bad = load_obj(path);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, path + ":2: face index 2 out of range (1 vertices so far)");

  Result<Mesh> missing = load_obj((dir / "missing.obj").string());
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message, (dir / "missing.obj").string() + ": cannot open: No such file or directory");

  Result<Mesh> directory = load_obj(dir.string());
  ASSERT_FALSE(directory);
  EXPECT_EQ(directory.error().message, dir.string() + ": cannot read: Is a directory");
}

TEST(ObjLoader, ReadsAHugePolygon) {
  std::string text;
  constexpr int kCorners = 20000;
  char line[64];
  for (int i = 0; i < kCorners; ++i) {
    const double a = 2.0 * 3.141592653589793 * i / kCorners;
    std::snprintf(line, sizeof line, "v %.9g %.9g 0\n", std::cos(a), std::sin(a));
    text += line;
  }
  text += "f";
  for (int i = 1; i <= kCorners; ++i) text += " " + std::to_string(i);
  const Mesh mesh = load(text);
  EXPECT_EQ(mesh.triangle_count(), static_cast<size_t>(kCorners - 2));
}

// Whatever hostile text comes in, the result is either a valid mesh or one error line that names
// the file and a line.
void ExpectMeshOrOneLineError(const std::string& text) {
  Result<Mesh> r = load_obj_from_string(text, "fuzz.obj");
  if (r) {
    const Status valid = validate_mesh(r.value());
    ASSERT_TRUE(valid.ok()) << valid.error().message;
    return;
  }
  const std::string& m = r.error().message;
  ASSERT_EQ(m.rfind("fuzz.obj:", 0), 0u) << m;
  ASSERT_EQ(m.find('\n'), std::string::npos) << m;
  ASSERT_EQ(m.find('\r'), std::string::npos) << m;
  ASSERT_EQ(m.find('\0'), std::string::npos) << m;
}

// Lines built from OBJ-like fragments and raw bytes.
TEST(ObjLoader, SurvivesRandomGarbage) {
  const std::vector<std::string> fragments = {"v",
                                              "vn",
                                              "f",
                                              "vt",
                                              "#",
                                              "/",
                                              "//",
                                              "1",
                                              "2",
                                              "3",
                                              "-1",
                                              "-2",
                                              "0",
                                              "-0",
                                              "1/1",
                                              "1//1",
                                              "2//-1",
                                              "-1/-1/-1",
                                              "3/2/1",
                                              "999999999999",
                                              "-999999999999",
                                              "18446744073709551616",
                                              "4294967297",
                                              "2147483648",
                                              "nan",
                                              "inf",
                                              "-inf",
                                              "1e39",
                                              "1e-39",
                                              "0.5",
                                              "-2.5",
                                              "+",
                                              "+-1",
                                              "1/",
                                              "//1",
                                              "1///1",
                                              "\t",
                                              "\r",
                                              " ",
                                              std::string(1, '\0'),
                                              "\xff\xfe",
                                              "o",
                                              "g",
                                              "usemtl",
                                              "s 1",
                                              "\\",
                                              "f 1 2 3",
                                              "v 0 0 0",
                                              "vn 0 0 1",
                                              "1e",
                                              ".",
                                              "-"};
  std::mt19937 rng(20240607);
  std::uniform_int_distribution<size_t> pick(0, fragments.size() - 1);
  for (int document = 0; document < 3000; ++document) {
    std::string text;
    const unsigned lines = 1 + rng() % 40;
    for (unsigned l = 0; l < lines; ++l) {
      const unsigned tokens = rng() % 9;
      for (unsigned t = 0; t < tokens; ++t) {
        if (rng() % 10 == 0)
          text += static_cast<char>(rng() % 256);
        else
          text += fragments[pick(rng)];
        if (rng() % 4 != 0) text += ' ';
      }
      text += '\n';
    }
    ExpectMeshOrOneLineError(text);
    if (HasFatalFailure()) return;
  }
}

// A valid file with a few bytes changed, inserted or deleted: close to real input, so the deeper
// paths (de-duplication, computed normals) run on broken data too.
TEST(ObjLoader, SurvivesMutatedFiles) {
  const std::string original =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
      "vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\n"
      "f 1//1 4//1 3//1 2//1\nf 5//2 6//2 7//2 8//2\nf 1/1/3 2/2/3 6/3/3 5/4/3\n"
      "f 4 8 7 3\nf -8 -4 -1 -5\nf 2 3 7 6\n";
  const std::string alphabet = "0123456789-+./ \n\tvnf#e";
  std::mt19937 rng(99);
  int loaded = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    std::string text = original;
    const unsigned mutations = rng() % 4;
    for (unsigned k = 0; k < mutations; ++k) {
      const size_t at = rng() % text.size();
      const char c = rng() % 8 == 0 ? static_cast<char>(rng() % 256) : alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0: text[at] = c; break;
        case 1: text.insert(text.begin() + static_cast<std::ptrdiff_t>(at), c); break;
        default: text.erase(at, 1); break;
      }
    }
    Result<Mesh> r = load_obj_from_string(text, "fuzz.obj");
    loaded += r ? 1 : 0;
    ExpectMeshOrOneLineError(text);
    if (HasFatalFailure()) return;
  }
  // Both outcomes must have been exercised for the test to mean anything.
  EXPECT_GT(loaded, 500);
  EXPECT_LT(loaded, 4500);
}

}  // namespace
}  // namespace envmap
