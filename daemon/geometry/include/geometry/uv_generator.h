// Generates the UV buffer for a mesh, an object transform and an eye position: reflection vectors
// per vertex, cube clipping for triangles that straddle faces, atlas UVs (affine and projective).
//
// The work a pose does not need is skipped: back-face culling (optional) happens before any
// reflection or clipping; a vertex's reflection is computed once however many triangles share it;
// triangles wholly inside one face take a fast path that only writes three indices; scratch memory
// lives in the generator and is reused, so the hot loop does not allocate per triangle.
#pragma once

#include <memory>
#include <optional>

#include <glm/vec3.hpp>

#include "geometry/mesh.h"
#include "geometry/reflection.h"
#include "geometry/result.h"
#include "geometry/transform.h"
#include "geometry/uv_buffer.h"

namespace envmap {

struct UvOptions {
  AtlasLayout layout;
  bool cull_backfaces = false;
  // An edge whose end reflections are further apart than this is split at its midpoint, with the true
  // reflection there, before clipping. Capped at 90 degrees: below that the flat triangle of
  // reflections keeps at least 1/sqrt(3) from the cube centre, so interpolated directions stay sound.
  float max_edge_angle_deg = 90.0f;
  int max_subdivision_depth = 4;  // split levels per mesh triangle, 0 = never split
  std::optional<BoxProjection> box_projection;  // parallax correction for a box room
  // Equal options give equal buffers for the same mesh, transform and eye (caches key on this).
  friend bool operator==(const UvOptions&, const UvOptions&) = default;
};

class UvGenerator {
 public:
  UvGenerator();
  ~UvGenerator();
  UvGenerator(UvGenerator&&) noexcept;
  UvGenerator& operator=(UvGenerator&&) noexcept;

  // Fills `out` (its storage is reused). Fails, naming the element, on a mesh that does not
  // validate, an eye that coincides with a vertex, a non-finite eye, or invalid options; `out` is
  // then empty. The output never holds NaN or Inf.
  Status generate(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                  const UvOptions& options, UvBuffer& out);

  struct Scratch;  // reused buffers; defined in the .cpp

 private:
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace envmap
