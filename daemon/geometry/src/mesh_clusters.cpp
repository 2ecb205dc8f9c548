#include "geometry/mesh_clusters.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "geometry/vector_util.h"

namespace envmap {
namespace {

// A triangle whose normal is less than this fraction of |e1| |e2| (a corner angle under about
// 0.006 degrees) is too thin for its float normal, after the object transform, to be trusted to
// agree with the exact one: its cluster keeps no cone.
constexpr double kThinTriangle = 1e-4;
// Normals spread past about 84 degrees from the axis: the cone would reject almost no eye.
constexpr double kWidestConeCosine = 0.1;
// Relative slack of the view-plane test, far above float rounding of the transformed positions.
constexpr double kPlaneMargin = 1e-5;

glm::dvec3 to_d(const glm::vec3& v) { return glm::dvec3(v); }

// A triangle's cross product of its edges (twice its area along its normal) and the product of the
// two edges' lengths, in double: what the run and cone tests need of it.
struct FaceNormal {
  glm::dvec3 cross;
  double edge_product;
};
FaceNormal face_normal(const Mesh& mesh, size_t t) {
  const glm::dvec3 p0 = to_d(mesh.positions[mesh.indices[3 * t]]);
  const glm::dvec3 e1 = to_d(mesh.positions[mesh.indices[3 * t + 1]]) - p0;
  const glm::dvec3 e2 = to_d(mesh.positions[mesh.indices[3 * t + 2]]) - p0;
  return {glm::cross(e1, e2), glm::length(e1) * glm::length(e2)};
}

// The face normals of one cluster's run, each computed once for both the run and the cone.
using RunNormals = std::array<FaceNormal, kMaxClusterTriangles>;

// How many triangles from `first` on make one cluster: up to kMaxClusterTriangles, while each face
// normal stays within kRunSpreadCosine of the first one's, so that the cone stays narrow where the
// mesh order turns quickly (around a torus's tube, along a coarse sphere's ring); at least
// kMinRun, so that a mesh in scattered order costs a cluster test per four triangles, not per
// triangle. A degenerate first triangle starts a run of its own length limit; its cluster gets no
// cone anyway. Fills `normals` for the run's triangles.
constexpr double kRunSpreadCosine = 0.85;  // about 32 degrees
constexpr size_t kMinRun = 4;
size_t run_length(const Mesh& mesh, size_t first, RunNormals& normals) {
  const size_t limit = std::min<size_t>(kMaxClusterTriangles, mesh.triangle_count() - first);
  normals[0] = face_normal(mesh, first);
  const glm::dvec3 g0 = normals[0].cross;
  const double l0 = glm::length(g0);
  const size_t fixed = l0 > 0.0 ? std::min(kMinRun, limit) : limit;
  for (size_t n = 1; n < fixed; ++n) normals[n] = face_normal(mesh, first + n);
  size_t n = fixed;
  while (n < limit) {
    normals[n] = face_normal(mesh, first + n);
    const glm::dvec3& g = normals[n].cross;
    const double l = glm::length(g);
    if (l > 0.0 && glm::dot(g, g0) < kRunSpreadCosine * l * l0) break;
    ++n;
  }
  return n;
}

// The cone of a cluster's face normals: kNoCone where a triangle is too thin or they spread too wide.
void bound_normals(const RunNormals& normals, MeshCluster& c) {
  std::array<glm::dvec3, kMaxClusterTriangles> unit;
  glm::dvec3 sum(0.0);
  for (uint32_t i = 0; i < c.triangle_count; ++i) {
    const double area2 = glm::length(normals[i].cross);
    if (!(area2 > kThinTriangle * normals[i].edge_product)) return;  // cone_sine stays kNoCone
    unit[i] = normals[i].cross / area2;
    sum += unit[i];
  }
  if (!(glm::length(sum) > 1e-6 * c.triangle_count)) return;
  const glm::dvec3 axis = glm::normalize(sum);
  double cos_min = 1.0;
  for (uint32_t i = 0; i < c.triangle_count; ++i) cos_min = std::min(cos_min, glm::dot(unit[i], axis));
  if (!(cos_min > kWidestConeCosine)) return;
  const double sine = std::sqrt(std::max(0.0, 1.0 - cos_min * cos_min)) + MeshClusters::kConeMargin;
  if (!(sine < 1.0)) return;
  c.cone_axis = glm::vec3(axis);
  c.cone_sine = static_cast<float>(sine);
}

// The sphere of the cluster's corners: around the middle of their box, its radius measured in double
// from the centre as stored and rounded up, so that it holds every corner exactly.
void bound_corners(const Mesh& mesh, MeshCluster& c) {
  glm::dvec3 lo(INFINITY), hi(-INFINITY);
  const uint32_t* first = mesh.indices.data() + 3 * size_t{c.first_triangle};
  const uint32_t* last = first + 3 * size_t{c.triangle_count};
  for (const uint32_t* i = first; i != last; ++i) {
    lo = glm::min(lo, to_d(mesh.positions[*i]));
    hi = glm::max(hi, to_d(mesh.positions[*i]));
  }
  c.centre = glm::vec3(0.5 * (lo + hi));
  double r = 0.0;
  for (const uint32_t* i = first; i != last; ++i)
    r = std::max(r, glm::length(to_d(mesh.positions[*i]) - to_d(c.centre)));
  c.radius = std::nextafter(static_cast<float>(r * (1.0 + 1e-7)), INFINITY);
}

// A double rounded up to the next float and a relative 1e-6 beyond (the float unit normals the
// generator reads differ from these doubles' inputs by rounding only).
float round_up(double x) { return std::nextafter(static_cast<float>(x * (1.0 + 1e-6) + 1e-9), INFINITY); }

// MeshCluster's edge shape, from the unit normals the generator reads for an unmoved mesh.
void bound_edges(const Mesh& mesh, const std::vector<glm::vec3>& unit_normals, MeshCluster& c) {
  double length = 0.0, angle = 0.0, lift = 0.0;
  const uint32_t* first = mesh.indices.data() + 3 * size_t{c.first_triangle};
  for (size_t t = 0; t < c.triangle_count; ++t) {
    const uint32_t* tri = first + 3 * t;
    for (size_t e = 0; e < 3; ++e) {
      const uint32_t a = tri[e], b = tri[(e + 1) % 3];
      const glm::dvec3 d = to_d(mesh.positions[b]) - to_d(mesh.positions[a]);
      const glm::dvec3 na = to_d(unit_normals[a]), nb = to_d(unit_normals[b]);
      length = std::max(length, glm::length(d));
      angle = std::max(angle, std::atan2(glm::length(glm::cross(na, nb)), glm::dot(na, nb)));
      lift = std::max(lift, std::fabs(glm::dot(d, na)) + std::fabs(glm::dot(d, nb)));
    }
  }
  c.edge_length = round_up(length);
  c.normal_angle = round_up(angle);
  c.edge_lift = round_up(lift);
}

}  // namespace

Result<MeshClusters> MeshClusters::build(const Mesh& mesh) {
  if (Status s = validate_mesh(mesh); !s) return s.error();
  MeshClusters out;
  out.vertices_ = mesh.vertex_count();
  out.triangles_ = mesh.triangle_count();
  out.unit_normals_.resize(mesh.vertex_count());
  for (size_t v = 0; v < mesh.vertex_count(); ++v)
    if (!safe_normalize(mesh.normals[v], out.unit_normals_[v]))
      return Error{"vertex " + std::to_string(v) + ": normal cannot be normalised"};
  const size_t nt = mesh.triangle_count();
  RunNormals normals;
  for (size_t first = 0; first < nt;) {
    MeshCluster c;
    c.first_triangle = static_cast<uint32_t>(first);
    c.triangle_count = static_cast<uint32_t>(run_length(mesh, first, normals));
    bound_corners(mesh, c);
    bound_normals(normals, c);
    bound_edges(mesh, out.unit_normals_, c);
    out.clusters_.push_back(c);
    first += c.triangle_count;
  }
  return out;
}

ClusterCuller::ClusterCuller(const ObjectTransform& transform, glm::vec3 eye, const ViewPyramid* view,
                             bool cull_backfaces)
    : cull_(cull_backfaces) {
  const glm::dmat4 model(transform.model());
  const glm::dmat3 linear(model);
  const glm::dvec3 translation(model[3]);
  const glm::dvec3 e = glm::inverse(linear) * (glm::dvec3(eye) - translation);
  ex_ = e.x;
  ey_ = e.y;
  ez_ = e.z;
  facing_sign_ = glm::determinant(linear) < 0.0 ? -1.0 : 1.0;
  if (view) {
    // World plane m.(p - apex) < 0 for p = A q + t: (A^T m).q + m.(t - apex) < 0 in object space.
    for (const glm::vec3& m : view->inward) {
      const glm::dvec3 md(m);
      const glm::dvec3 n = glm::transpose(linear) * md;
      plane_[planes_++] = Plane{n.x, n.y, n.z, glm::dot(md, translation - glm::dvec3(view->apex)), glm::length(n)};
    }
  }
}

ClusterCuller::Verdict ClusterCuller::test(const MeshCluster& c) const {
  const double cx = c.centre.x, cy = c.centre.y, cz = c.centre.z, r = c.radius;
  for (int i = 0; i < planes_; ++i) {
    const Plane& p = plane_[i];
    const double signed_distance = p.nx * cx + p.ny * cy + p.nz * cz + p.offset;
    const double margin =
        kPlaneMargin * (p.length * (std::fabs(cx) + std::fabs(cy) + std::fabs(cz) + r) + std::fabs(p.offset));
    if (signed_distance + r * p.length < -margin) return Verdict::OutsideView;
  }
  if (cull_ && c.cone_sine < 1.0f) {
    // Every normal n of the cone and every point q of the sphere have n.(eye - q) < 0 when the axis
    // points away from the eye by more than the cone's half-angle plus the sphere's angular radius:
    // axis.(centre - eye) >= |centre - eye| sin(theta) + r (a sufficient form of that condition).
    const double dx = cx - ex_, dy = cy - ey_, dz = cz - ez_;
    const glm::dvec3 axis(c.cone_axis);
    const double along = facing_sign_ * (axis.x * dx + axis.y * dy + axis.z * dz);
    const double bound = std::sqrt(dx * dx + dy * dy + dz * dz) * double{c.cone_sine} + r;
    if (along >= bound) return Verdict::FacesAway;
    // The mirror image: every normal faces every point's view of the eye.
    if (-along >= bound) return Verdict::FacesEye;
  }
  return Verdict::Visit;
}

}  // namespace envmap
