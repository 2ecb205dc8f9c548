#include "geometry/cube_clip.h"

#include <algorithm>
#include <cstring>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "clip_checks.h"

namespace envmap {
namespace {

using test::bary_area_fraction;
using test::raw_st;

const std::array<glm::dvec3, 3> kPositions = {glm::dvec3(0, 0, 0), glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0)};

ClipResult<double> clip(const std::array<glm::dvec3, 3>& directions) {
  ClipResult<double> out;
  clip_triangle(test::corners_from(kPositions, directions), out);
  return out;
}

std::set<CubeFace> faces_of(const ClipResult<double>& r) {
  std::set<CubeFace> s;
  for (int i = 0; i < r.piece_count; ++i) s.insert(r.pieces[static_cast<size_t>(i)].face);
  return s;
}

double total_fraction(const ClipResult<double>& r) {
  double sum = 0.0;
  for (int i = 0; i < r.piece_count; ++i) sum += bary_area_fraction(r.pieces[static_cast<size_t>(i)]);
  return sum;
}

void expect_points_on_their_faces(const ClipResult<double>& r) {
  for (int i = 0; i < r.piece_count; ++i) {
    const ClipPiece<double>& piece = r.pieces[static_cast<size_t>(i)];
    for (int k = 0; k < piece.count; ++k) {
      const glm::dvec2 st = raw_st(piece.face, piece.points[static_cast<size_t>(k)].direction);
      EXPECT_GE(st.x, -1e-12);
      EXPECT_LE(st.x, 1 + 1e-12);
      EXPECT_GE(st.y, -1e-12);
      EXPECT_LE(st.y, 1 + 1e-12);
    }
  }
}

TEST(CubeClip, OneFaceGivesTheWholeTriangle) {
  const ClipResult<double> r = clip({glm::dvec3(1, 0.1, 0.2), glm::dvec3(1, -0.3, 0.1), glm::dvec3(1, 0.2, -0.4)});
  ASSERT_EQ(r.piece_count, 1);
  EXPECT_EQ(r.pieces[0].face, CubeFace::PosX);
  EXPECT_EQ(r.pieces[0].count, 3);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(r.pieces[0].points[static_cast<size_t>(k)].corner, k);
}

// The paper's Fig. 2, left: one vertex on one face and two on another gives two pieces.
TEST(CubeClip, OneVertexOnOneFaceTwoOnAnotherGivesTwoPieces) {
  const ClipResult<double> r = clip({glm::dvec3(1, 0.1, 0.4), glm::dvec3(0.4, 0.2, 1), glm::dvec3(0.3, -0.2, 1)});
  ASSERT_EQ(r.piece_count, 2);
  EXPECT_EQ(faces_of(r), (std::set<CubeFace>{CubeFace::PosX, CubeFace::PosZ}));
  // One piece is a triangle (the lone vertex and two boundary points), the other a quadrilateral.
  std::vector<int> counts = {r.pieces[0].count, r.pieces[1].count};
  std::sort(counts.begin(), counts.end());
  EXPECT_EQ(counts, (std::vector<int>{3, 4}));
  EXPECT_NEAR(total_fraction(r), 1.0, 1e-12);
  expect_points_on_their_faces(r);
}

// The paper's Fig. 2, right: three vertices on three faces give three pieces meeting at the cube corner.
TEST(CubeClip, ThreeFacesAroundACubeCornerGiveThreePieces) {
  const ClipResult<double> r = clip({glm::dvec3(1, 0.6, 0.5), glm::dvec3(0.5, 1, 0.6), glm::dvec3(0.6, 0.5, 1)});
  ASSERT_EQ(r.piece_count, 3);
  EXPECT_EQ(faces_of(r), (std::set<CubeFace>{CubeFace::PosX, CubeFace::PosY, CubeFace::PosZ}));
  EXPECT_NEAR(total_fraction(r), 1.0, 1e-12);
  expect_points_on_their_faces(r);
  // Every piece has the interior corner point, with the same bits in all three, on direction (1,1,1).
  std::vector<glm::dvec3> corner_points;
  for (int i = 0; i < 3; ++i) {
    const ClipPiece<double>& piece = r.pieces[static_cast<size_t>(i)];
    EXPECT_EQ(piece.count, 4);
    for (int k = 0; k < piece.count; ++k) {
      const glm::dvec3 b = piece.points[static_cast<size_t>(k)].bary;
      if (b.x > 0 && b.y > 0 && b.z > 0) corner_points.push_back(piece.points[static_cast<size_t>(k)].position);
    }
  }
  ASSERT_EQ(corner_points.size(), 3u);
  EXPECT_EQ(std::memcmp(&corner_points[0], &corner_points[1], sizeof(glm::dvec3)), 0);
  EXPECT_EQ(std::memcmp(&corner_points[0], &corner_points[2], sizeof(glm::dvec3)), 0);
}

// Two corners on +X and +Z whose edge passes over +Y: a face no corner is on still gets its piece.
TEST(CubeClip, AnEdgeCanCrossAFaceNoCornerIsOn) {
  const ClipResult<double> r = clip({glm::dvec3(1, 0.95, 0.1), glm::dvec3(0.1, 0.95, 1), glm::dvec3(0.9, 0.7, 1)});
  EXPECT_EQ(faces_of(r), (std::set<CubeFace>{CubeFace::PosX, CubeFace::PosY, CubeFace::PosZ}));
  EXPECT_NEAR(total_fraction(r), 1.0, 1e-12);
  expect_points_on_their_faces(r);
}

// A vertex exactly on the +X/+Y boundary belongs to both pieces, each with its own face's UV.
TEST(CubeClip, BoundaryVertexGetsOneUvPerFace) {
  const glm::dvec3 on_boundary(1, 1, 0.2);
  const ClipResult<double> r = clip({on_boundary, glm::dvec3(1, 0.5, -0.3), glm::dvec3(0.5, 1, -0.2)});
  ASSERT_EQ(faces_of(r), (std::set<CubeFace>{CubeFace::PosX, CubeFace::PosY}));
  int seen = 0;
  for (int i = 0; i < r.piece_count; ++i) {
    const ClipPiece<double>& piece = r.pieces[static_cast<size_t>(i)];
    for (int k = 0; k < piece.count; ++k)
      if (piece.points[static_cast<size_t>(k)].position == kPositions[0]) {
        ++seen;
        const glm::dvec2 st = face_st(piece.face, piece.points[static_cast<size_t>(k)].direction);
        if (piece.face == CubeFace::PosX) {
          EXPECT_EQ(st.y, 0.0);  // tc = -ry/|rx| = -1: the top edge
        } else {
          EXPECT_EQ(st.x, 1.0);  // +Y: sc = rx/|ry| = 1, the right edge
        }
      }
  }
  EXPECT_EQ(seen, 2);
  EXPECT_NEAR(total_fraction(r), 1.0, 1e-12);
}

// A triangle lying on a boundary plane (zero solid angle) goes to the face that wins the tie, once.
TEST(CubeClip, TriangleInABoundaryPlaneGoesToTheTieWinnerOnce) {
  const ClipResult<double> r = clip({glm::dvec3(1, 1, 0.1), glm::dvec3(1, 1, -0.2), glm::dvec3(2, 2, 0.3)});
  ASSERT_EQ(r.piece_count, 1);
  EXPECT_EQ(r.pieces[0].face, CubeFace::PosX);
  EXPECT_NEAR(total_fraction(r), 1.0, 1e-12);
}

// The six cones partition direction space: a triangle of one repeated direction lands on exactly the
// face select_face names, for random directions and for every tie direction.
TEST(CubeClip, ConesAgreeWithSelectFace) {
  std::vector<glm::dvec3> dirs;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x || y || z) dirs.emplace_back(x, y, z);
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int i = 0; i < 2000; ++i) dirs.emplace_back(g(rng), g(rng), g(rng));
  for (const glm::dvec3& d : dirs) {
    const ClipResult<double> r = clip({d, d, d});
    ASSERT_EQ(r.piece_count, 1) << d.x << " " << d.y << " " << d.z;
    EXPECT_EQ(r.pieces[0].face, select_face(d));
  }
}

// Two triangles sharing an edge compute bit-identical boundary points on it, whatever their winding.
TEST(CubeClip, NeighboursShareBoundaryPointsBitForBit) {
  std::mt19937 rng(11);
  std::normal_distribution<float> g;
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int compared = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    const glm::vec3 centre = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
    auto near_dir = [&] { return glm::normalize(centre + 0.6f * glm::vec3(u(rng), u(rng), u(rng))); };
    const glm::vec3 pa(u(rng), u(rng), u(rng)), pb(u(rng), u(rng), u(rng));
    const glm::vec3 pc(u(rng), u(rng), u(rng)), pd(u(rng), u(rng), u(rng));
    const glm::vec3 da = near_dir(), db = near_dir(), dc = near_dir(), dd = near_dir();
    ClipResult<float> left, right;
    clip_triangle(test::corners_from<float>({pa, pb, pc}, {da, db, dc}), left);
    clip_triangle(test::corners_from<float>({pb, pa, pd}, {db, da, dd}), right);
    auto shared_edge_points = [](const ClipResult<float>& r, int opposite) {
      std::vector<glm::vec3> pts;
      for (int i = 0; i < r.piece_count; ++i)
        for (int k = 0; k < r.pieces[static_cast<size_t>(i)].count; ++k) {
          const ClipPoint<float>& p = r.pieces[static_cast<size_t>(i)].points[static_cast<size_t>(k)];
          if (p.corner < 0 && p.bary[opposite] == 0.0f) pts.push_back(p.position);
        }
      return pts;
    };
    const std::vector<glm::vec3> a = shared_edge_points(left, 2), b = shared_edge_points(right, 2);
    for (const glm::vec3& p : a) {
      bool found = false;
      for (const glm::vec3& q : b) found = found || std::memcmp(&p, &q, sizeof p) == 0;
      EXPECT_TRUE(found) << "boundary point of one triangle is missing from its neighbour";
      ++compared;
    }
    EXPECT_EQ(a.size(), b.size());
  }
  EXPECT_GT(compared, 1000);
}

}  // namespace
}  // namespace envmap
