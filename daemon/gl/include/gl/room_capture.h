// The paper's way of making the environment: the room's six walls drawn with their textures into six
// framebuffer renders from the capture centre, one 90-degree square view per cube face, each read
// back as that face's image.
//
// Each face's view-projection is built straight from the cube-face table (cube_face.h), not from a
// lookAt: clip = (sc, tc, depth, |ma|) of the direction p - capture_centre, so NDC x is sc/|ma| and
// NDC y is tc/|ma|. Framebuffer column i and row j (GL's row 0 at the bottom, read back BottomFirst)
// then have their pixel centre at s = (i + 0.5)/N, t = (j + 0.5)/N: exactly the texel centres at
// which render_cube_faces traces its rays, so the two agree up to the rasteriser's filtering
// precision. (The table is left-handed seen from inside, so the projection mirrors; culling is off.)
//
// A wall is a quad on its plane with its wall coordinates (scene.h) at the corners; they are linear on
// the plane, so perspective-correct interpolation gives each pixel the exact wall (s, t), sampled
// bilinearly and clamped to the edge like sample_bilinear.
//
// A one-off per environment, not per frame: the GL objects are created for the capture and deleted
// after it. The context is made current; it is left with its framebuffer, program and texture
// bindings changed (the renderer sets all of its state each frame).
#pragma once

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/cube_face.h"
#include "geometry/scene.h"
#include "gl/context.h"
#include "gl/cube_faces.h"

namespace envmap::gl {

// The matrix above for face f from `centre`; near and far are distances along the face's axis.
glm::mat4 cube_face_view_projection(CubeFace f, glm::vec3 centre, float near_plane, float far_plane);

// Renders scene.room with scene.walls (the mirror is not drawn: the environment is what it reflects)
// into six faces of face_size (in [1, AtlasLayout::kMaxFaceSize] and within the GL limits).
Result<CubeFaces> capture_room_faces(Context& context, const Scene& scene, int face_size);

// A re-capture of some faces: renders only the faces in `which` into `faces` (each becomes face_size
// square) and leaves the others exactly as they are, so a room whose walls changed where only some
// faces see them costs those faces (update_environment_faces then uploads only them). A face
// rendered here equals the same face of the six-face capture bit for bit (the same draws). An empty
// mask renders nothing. On failure `faces` is unchanged.
Status capture_room_faces(Context& context, const Scene& scene, int face_size, FaceMask which, CubeFaces& faces);

}  // namespace envmap::gl
