// Closed-mesh detection (mesh_topology.h): the built-in shapes are closed and outward once their
// seams are welded; open, flipped, inverted and non-manifold meshes are not; and back faces count as
// hidden only for an eye outside the moved bounds and a transform that keeps the winding.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "geometry/mesh_builtin.h"
#include "geometry/mesh_topology.h"

namespace envmap {
namespace {

TEST(MeshTopology, TheBuiltInShapesAreClosedAndOutward) {
  for (const Mesh& m : {make_uv_sphere_with_triangles(4000).value(), make_icosphere({.level = 3}).value(),
                        make_torus({}).value(), make_smooth_cube({.subdivisions = 4}).value()}) {
    const MeshTopology t = analyse_topology(m);
    EXPECT_TRUE(t.closed);
    EXPECT_TRUE(t.outward);
  }
}

TEST(MeshTopology, OpenFlippedInvertedAndNonManifoldMeshesAreNot) {
  const Mesh sphere = make_icosphere({.level = 2}).value();
  Mesh open = sphere;
  open.indices.resize(open.indices.size() - 3);  // one triangle missing: a hole
  EXPECT_FALSE(analyse_topology(open).closed);

  Mesh flipped = sphere;
  std::swap(flipped.indices[1], flipped.indices[2]);  // one triangle wound the other way
  EXPECT_FALSE(analyse_topology(flipped).closed);

  Mesh inverted = sphere;
  for (size_t t = 0; t < inverted.triangle_count(); ++t)
    std::swap(inverted.indices[3 * t + 1], inverted.indices[3 * t + 2]);
  const MeshTopology in = analyse_topology(inverted);
  EXPECT_TRUE(in.closed);
  EXPECT_FALSE(in.outward) << "closed but facing inward: culling would drop what is seen";

  Mesh doubled = sphere;  // a second copy of one triangle: three triangles on its edges
  doubled.indices.insert(doubled.indices.end(), sphere.indices.begin(), sphere.indices.begin() + 3);
  EXPECT_FALSE(analyse_topology(doubled).closed);

  Mesh bad = sphere;
  bad.indices[0] = static_cast<uint32_t>(bad.positions.size());  // out of range: not a mesh to cull
  EXPECT_FALSE(analyse_topology(bad).closed);
  EXPECT_FALSE(analyse_topology(Mesh{}).closed);
}

TEST(MeshTopology, BackFacesAreHiddenOnlyFromOutsideAndWithoutAMirroringTransform) {
  const MeshTopology t = analyse_topology(make_icosphere({.level = 2}).value());
  const ObjectTransform identity;
  EXPECT_TRUE(backfaces_hidden(t, identity, glm::vec3(0.6f, 1.2f, 3.2f)));
  EXPECT_FALSE(backfaces_hidden(t, identity, glm::vec3(0.0f, 0.0f, 0.5f))) << "inside the bounds";
  EXPECT_FALSE(backfaces_hidden(t, identity, glm::vec3(0.9f, 0.9f, 0.0f))) << "in the box, though outside the sphere";
  const ObjectTransform moved =
      ObjectTransform::from_model(glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, 3))).value();
  EXPECT_FALSE(backfaces_hidden(t, moved, glm::vec3(0.0f, 0.0f, 3.5f))) << "the box moves with the mesh";
  EXPECT_TRUE(backfaces_hidden(t, moved, glm::vec3(0.0f, 0.0f, 0.5f)));
  const ObjectTransform mirrored =
      ObjectTransform::from_model(glm::scale(glm::mat4(1.0f), glm::vec3(-1, 1, 1))).value();
  EXPECT_FALSE(backfaces_hidden(t, mirrored, glm::vec3(0.6f, 1.2f, 3.2f))) << "a mirroring transform turns the winding";
  MeshTopology open = t;
  open.closed = open.outward = false;
  EXPECT_FALSE(backfaces_hidden(open, identity, glm::vec3(0.6f, 1.2f, 3.2f)));
}

}  // namespace
}  // namespace envmap
