// Built-in meshes: the shapes of tests, benchmarks and the reference scene.
//
// Every mesh is closed (each undirected edge is shared by exactly two triangles, walked in opposite
// directions), counter-clockwise seen from outside, centred on the origin, with unit normals
// pointing outwards, and shares its vertices (no seams: Mesh has no texture coordinates, so nothing
// needs splitting). Normals are computed in double from the analytic surface and rounded once.
// Shapes with an axis (UV sphere poles, torus) have it along +y.
//
// Parameters are validated: a bad one returns an Error naming the shape and the parameter, as does a
// mesh larger than kMaxBuiltinTriangles. Designated initialisers read well:
//   make_uv_sphere({.rings = 32, .segments = 64})
#pragma once

#include <cstddef>
#include <cstdint>

#include "common/result.h"
#include "geometry/mesh.h"

namespace envmap {

// A guard against runaway parameters (about 400 MB of indices), well above the benchmark's 1M
// triangles and an icosphere of level 10 (21M).
inline constexpr uint64_t kMaxBuiltinTriangles = uint64_t{1} << 25;

// Latitude/longitude sphere. `rings` latitude bands from pole to pole (>= 2), `segments` longitude
// slices (>= 3). Each pole is a single vertex closed by a triangle fan, so no triangle has zero area.
//   vertices  = segments * (rings - 1) + 2
//   triangles = 2 * segments * (rings - 1)     (segments per fan, 2 * segments per inner band)
struct UvSphereParams {
  int rings = 32;
  int segments = 64;
  float radius = 1.0f;
};
Result<Mesh> make_uv_sphere(const UvSphereParams& params);

// A UV sphere with about `approx_triangles` triangles (>= 1) and segments = about 2 * rings, which
// keeps the quads near the equator square. The count is within rings - 1 of the request (relative
// error at most about 1/(2 sqrt(approx))): 1k -> 990, 10k -> 10 000, 100k -> 99 856, 1M -> 1 000 000.
// Requests below 6 give the smallest sphere (rings 2, segments 3: 6 triangles).
Result<Mesh> make_uv_sphere_with_triangles(size_t approx_triangles, float radius = 1.0f);

// Geodesic sphere: an icosahedron whose triangles are split into four `level` times (0..10), each
// new vertex pushed onto the sphere. Midpoints are shared between the two triangles of an edge.
//   vertices  = 10 * 4^level + 2
//   triangles = 20 * 4^level
struct IcosphereParams {
  int level = 3;
  float radius = 1.0f;
};
Result<Mesh> make_icosphere(const IcosphereParams& params);

// Ring torus around the y axis: the tube's centre circle of radius `major_radius` lies in the xz
// plane, the tube has radius `minor_radius`, 0 < minor_radius < major_radius. `major_segments` (>= 3)
// steps around the ring, `minor_segments` (>= 3) around the tube.
//   vertices  = major_segments * minor_segments
//   triangles = 2 * major_segments * minor_segments
struct TorusParams {
  float major_radius = 1.0f;
  float minor_radius = 0.25f;
  int major_segments = 64;
  int minor_segments = 32;
};
Result<Mesh> make_torus(const TorusParams& params);

// Axis-aligned cube [-half_size, half_size]^3 whose normals are the normalised position direction,
// as if it were a sphere, and whose vertices are shared across faces, so the shading is smooth across
// the edges. Reflections then sweep across the flat faces far faster than on a sphere: a deliberately
// hard case for per-vertex reflection mapping. Each face is a `subdivisions` x `subdivisions` grid of
// quads (>= 1), two triangles each.
//   vertices  = 6 * subdivisions^2 + 2
//   triangles = 12 * subdivisions^2
struct SmoothCubeParams {
  int subdivisions = 8;
  float half_size = 1.0f;
};
Result<Mesh> make_smooth_cube(const SmoothCubeParams& params);

}  // namespace envmap
