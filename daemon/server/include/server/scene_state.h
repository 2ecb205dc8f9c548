// The daemon's current scene, on the CPU: the mirror mesh and its transform, the room, the six
// environment faces, and generation numbers that change whenever something a cached result depends
// on changes (the UV cache keys on geometry_generation; the renderer re-uploads on either). The
// environment also records which faces each change touched, so that the renderer re-uploads only
// the faces a camera refreshed since its last upload (environment_changes_since).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include "geometry/cube_face.h"
#include "geometry/mesh.h"
#include "geometry/mesh_clusters.h"
#include "geometry/mesh_topology.h"
#include "geometry/scene.h"
#include "geometry/transform.h"
#include "gl/cube_faces.h"
#include "protocol/errors.h"
#include "protocol/messages.h"

namespace envmap::server {

struct SceneConfig {
  int face_size = 256;             // environment faces (and wall textures) of the built-in room
  size_t sphere_triangles = 4000;  // tessellation of the default scene's mirror sphere
  // --env-exposure / scene.environment_exposure: stops for uploaded HDR images, to which each
  // upload adds its own exposure_stops (io/tone_map.h).
  float environment_exposure_stops = 0.0f;
};

// upload_environment's images as six faces: PNGs decoded, HDR files (version 2) decoded and
// tone-mapped with base_exposure_stops plus the request's exposure_stops, a one-image layout split.
// Pure CPU work with no scene state, so it runs on the decode thread while the GL thread renders. An
// HDR file whose header disagrees with its descriptor's size is refused before a pixel is decoded.
std::optional<protocol::MessageError> decode_environment(const protocol::UploadEnvironment& request, gl::CubeFaces& out,
                                                         float base_exposure_stops = 0.0f);
// The bytes decode_environment will hold at its peak, from the image descriptors alone (a PNG's
// width and height were checked against its IHDR by the protocol decoder, an HDR file's are checked
// against its header before decoding): the decoded images (an HDR image also its float pixels before
// tone mapping, 16 bytes per texel: io::hdr_decode_peak_bytes) and the split faces.
uint64_t decoded_environment_bytes(const protocol::UploadEnvironment& request);

// Triangles of a built-in object, from its parameters, before anything is allocated (0 for a mesh
// id).
uint64_t builtin_triangles(const protocol::SceneObject& object);

// What making the mirror's UV buffers needs of the scene, immutable and shared: the UV thread works
// from the one published at the last scene change while the GL thread may change the scene.
struct MirrorSnapshot {
  std::shared_ptr<const Mesh> mesh = std::make_shared<const Mesh>();
  std::shared_ptr<const MeshClusters> clusters;  // null when the mesh does not validate
  MeshTopology topology;
  ObjectTransform transform;
  Room room;
  uint64_t geometry_generation = 0;  // the UV buffers' mirror id
  bool environment_in_room = true;   // SceneState::environment_in_room, for the preset's box rule
};

class SceneState {
 public:
  explicit SceneState(const SceneConfig& config) : config_(config) {}

  // The paper's scene: the built-in room, its captured faces, the unit mirror sphere (as a mesh).
  Status load_default();

  // select_scene: builds the object (built-in, or `uploaded`: the mesh the request's id names, which
  // the caller looked up; null when the id names none), places it, sets the room. On failure the
  // scene is unchanged.
  std::optional<protocol::MessageError> select(const protocol::SelectScene& request, const Mesh* uploaded,
                                               const protocol::Limits& limits);
  // upload_environment, once decoded (decode_environment): the six faces. On failure the scene is
  // unchanged.
  std::optional<protocol::MessageError> set_environment(gl::CubeFaces faces);
  // A camera's refresh: the faces in `changed` replaced by those of `faces`, each of the current
  // faces' size (the room, the mirror and the other faces stay; the reference's walls of those faces
  // become the faces, as upload_environment's do). On failure the scene is unchanged.
  Status update_faces(const gl::CubeFaces& faces, FaceMask changed);

  // What changed in the environment after `generation` (an environment_generation() seen earlier):
  // the whole of it (the room, the face size, every face; or a generation this scene never had), or
  // the faces in `faces`.
  struct EnvironmentChanges {
    bool whole = true;
    FaceMask faces;
  };
  EnvironmentChanges environment_changes_since(uint64_t generation) const;

  const Mesh& mesh() const { return *mesh_; }
  // Shared with the UV thread's snapshot of the mirror (MirrorSnapshot), never changed in place.
  std::shared_ptr<const Mesh> shared_mesh() const { return mesh_; }
  // Whether the mirror is closed and outward (geometry/mesh_topology.h), found once per mirror: a
  // render of a closed mirror from outside skips its back faces.
  const MeshTopology& mirror_topology() const { return topology_; }
  // The mirror's clusters for UV generation (geometry/mesh_clusters.h), built once per mirror; null
  // when the mirror does not validate (the generator then says why).
  // Shared, not copied, by the renderer (gl::Renderer::set_mirror): one set per mirror.
  const MeshClusters* mirror_clusters() const { return clusters_.get(); }
  std::shared_ptr<const MeshClusters> shared_mirror_clusters() const { return clusters_; }
  const ObjectTransform& transform() const { return transform_; }
  const Room& room() const { return scene_.room; }
  MirrorSnapshot mirror_snapshot() const {
    return MirrorSnapshot{
        mesh_, clusters_, topology_, transform_, scene_.room, geometry_generation_, environment_in_room_};
  }
  const gl::CubeFaces& faces() const { return faces_; }
  // For the ray-traced reference: the room, walls equal to the faces, the mirror as a mesh.
  const Scene& scene() const { return scene_; }
  bool has_room() const { return has_room_; }
  // The environment was captured in the scene's room (the built-in room's walls, rendered into the
  // faces by load_default and each select_scene of it), so box projection is exact for it; uploaded
  // faces and a camera's are at infinity (render_quality.h).
  bool environment_in_room() const { return environment_in_room_; }
  uint64_t geometry_generation() const { return geometry_generation_; }
  uint64_t environment_generation() const { return environment_generation_; }

 private:
  void set_mirror(Mesh mesh, const ObjectTransform& transform);
  void environment_replaced();  // a new generation in which everything changed
  SceneConfig config_;
  Scene scene_;
  std::shared_ptr<const Mesh> mesh_ = std::make_shared<const Mesh>();
  MeshTopology topology_;
  std::shared_ptr<const MeshClusters> clusters_;
  ObjectTransform transform_;
  gl::CubeFaces faces_;
  bool has_room_ = true;
  bool environment_in_room_ = true;
  uint64_t geometry_generation_ = 0;
  uint64_t environment_generation_ = 0;
  uint64_t whole_environment_generation_ = 0;   // the last generation that replaced everything
  std::array<uint64_t, 6> face_generations_{};  // the last generation that changed each face
};

}  // namespace envmap::server
