// Wavefront OBJ meshes: positions, normals and faces.
//
// Read: `v x y z` (an optional w, or r g b vertex colours, are accepted and ignored), `vn x y z`,
// and `f` with corners in any of the forms v, v/vt, v//vn, v/vt/vn. Indices are 1-based, or negative
// for "relative to the last one defined so far"; a corner may only refer to vertices and normals
// defined above it. Faces with more than three corners are fan-triangulated from their first corner
// (exact for convex planar polygons). Texture indices are checked for syntax and otherwise ignored.
// Every other statement (vt, o, g, s, usemtl, mtllib, l, p, curves, ...), comments (#) and blank
// lines are skipped.
//
// Mesh holds one normal per position, so OBJ corners are de-duplicated by their (v, vn) pair: a
// position used with two normals becomes two vertices. Vertices no face refers to are dropped. Corners
// without a normal get a smooth one: the area-weighted sum of the face normals of the normal-less
// triangles around that position.
//
// Errors are one line naming the file and line, as compilers do:
//   "model.obj:12: face index 9 out of range (8 vertices so far)"
//   "model.obj:3: expected 3 numbers after 'v'"
// Malformed numbers, non-finite values, zero normals, faces with fewer than three corners, a file
// without faces and counts beyond the mesh limits (2^31 vertices or indices) are all errors; input
// is never trusted, so hostile text cannot crash the loader or make it read out of bounds.
#pragma once

#include <string>
#include <string_view>

#include "common/result.h"
#include "geometry/mesh.h"

namespace envmap {

// Reads the whole file and parses it; messages name the file by `path` as given.
Result<Mesh> load_obj(const std::string& path);

// Parses OBJ text held in memory; `name` stands for the file in messages.
Result<Mesh> load_obj_from_string(std::string_view text, std::string_view name);

}  // namespace envmap
