// Whether a mirror's back faces may be skipped: a closed, consistently outward-oriented mesh seen
// from outside its bounds hides every triangle that faces away from the eye behind one that faces
// it (a ray to a point on the far side enters the solid first), so dropping them changes no pixel.
// An uploaded mesh need not be closed, which is why renders keep back faces unless this says so.
//
// Closed and oriented: after welding vertices that share a position (bit for bit: the seams of UV
// spheres and the corners of smooth cubes duplicate positions with other normals) and leaving out
// triangles that weld to fewer than three distinct corners (zero area), every directed edge (a, b)
// of a triangle appears exactly once and its reverse (b, a) exactly once, in a neighbour. Outward:
// the signed volume sum p0 . (p1 x p2) / 6 is positive (counter-clockwise seen from outside).
//
// Costs a sort of the edges: O(n log n) in the triangles, done once per mesh (scene selection).
#pragma once

#include <glm/vec3.hpp>

#include "geometry/mesh.h"
#include "geometry/transform.h"

namespace envmap {

struct MeshTopology {
  bool closed = false;   // every edge has exactly one neighbour across it, oriented the other way
  bool outward = false;  // closed, and the signed volume is positive
  glm::vec3 bounds_min{0.0f}, bounds_max{0.0f};  // object space; zero for an empty mesh
};

MeshTopology analyse_topology(const Mesh& mesh);

// True when back-face culling is exact for an eye at `eye` (world space): a closed outward mesh and
// the eye outside its bounds as `transform` places them (the world box of the eight moved corners,
// a little widened against rounding). An eye inside the bounds may be inside the solid, where every
// triangle faces away and all of them are seen.
bool backfaces_hidden(const MeshTopology& topology, const ObjectTransform& transform, glm::vec3 eye);

}  // namespace envmap
