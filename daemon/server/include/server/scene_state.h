// The daemon's current scene, on the CPU: the mirror mesh and its transform, the room, the six
// environment faces, and generation numbers that change whenever something a cached result depends
// on changes (the UV cache keys on geometry_generation; the renderer re-uploads on either).
#pragma once

#include <cstdint>
#include <optional>

#include "geometry/mesh.h"
#include "geometry/scene.h"
#include "geometry/transform.h"
#include "gl/cube_faces.h"
#include "protocol/errors.h"
#include "protocol/messages.h"
#include "server/mesh_table.h"

namespace envmap::server {

struct SceneConfig {
  int face_size = 256;              // environment faces (and wall textures) of the built-in room
  size_t sphere_triangles = 4000;   // tessellation of the default scene's mirror sphere
};

class SceneState {
 public:
  explicit SceneState(const SceneConfig& config) : config_(config) {}

  // The paper's scene: the built-in room, its captured faces, the unit mirror sphere (as a mesh).
  Status load_default();

  // select_scene: builds the object (built-in or an uploaded mesh), places it, sets the room. On
  // failure the scene is unchanged.
  std::optional<protocol::MessageError> select(const protocol::SelectScene& request, const MeshTable& meshes,
                                               const protocol::Limits& limits);
  // upload_environment: six faces (raw RGBA8 or PNG). On failure the scene is unchanged.
  std::optional<protocol::MessageError> set_environment(const protocol::UploadEnvironment& request);

  const Mesh& mesh() const { return mesh_; }
  const ObjectTransform& transform() const { return transform_; }
  const Room& room() const { return scene_.room; }
  const gl::CubeFaces& faces() const { return faces_; }
  // For the ray-traced reference: the room, walls equal to the faces, the mirror as a mesh.
  const Scene& scene() const { return scene_; }
  bool has_room() const { return has_room_; }
  uint64_t geometry_generation() const { return geometry_generation_; }
  uint64_t environment_generation() const { return environment_generation_; }

 private:
  void set_mirror(Mesh mesh, const ObjectTransform& transform);
  SceneConfig config_;
  Scene scene_;
  Mesh mesh_;
  ObjectTransform transform_;
  gl::CubeFaces faces_;
  bool has_room_ = true;
  uint64_t geometry_generation_ = 0;
  uint64_t environment_generation_ = 0;
};

}  // namespace envmap::server
