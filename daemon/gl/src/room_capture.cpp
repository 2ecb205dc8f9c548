#include "gl/room_capture.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <string>
#include <utility>

#include "geometry/atlas_layout.h"
#include "gl/environment_textures.h"
#include "gl/offscreen_target.h"
#include "gl/shader_program.h"
#include "shaders.h"

namespace envmap::gl {
namespace {

constexpr const char* kWallVertex = R"(
uniform mat4 u_view_proj;
attribute vec3 a_position;
attribute vec2 a_uv;
varying vec2 v_uv;
void main() {
  v_uv = a_uv;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";
constexpr const char* kWallFragment = R"(
uniform sampler2D u_wall;
varying vec2 v_uv;
void main() { gl_FragColor = vec4(texture2D(u_wall, v_uv).rgb, 1.0); }
)";

constexpr int kFloatsPerVertex = 5;  // position xyz, wall uv

// Every GL object of one capture, deleted on every return path (the context is current throughout).
struct CaptureObjects {
  const GlApi& gl;
  GLuint program = 0;
  GLuint vbo = 0, ibo = 0;
  std::array<GLuint, 6> walls{};
  OffscreenTarget target;

  explicit CaptureObjects(const GlApi& api) : gl(api) {}
  CaptureObjects(const CaptureObjects&) = delete;
  CaptureObjects& operator=(const CaptureObjects&) = delete;
  ~CaptureObjects() {
    target.release(gl);
    for (GLuint& t : walls)
      if (t != 0) gl.DeleteTextures(1, &t);
    if (vbo != 0) gl.DeleteBuffers(1, &vbo);
    if (ibo != 0) gl.DeleteBuffers(1, &ibo);
    if (program != 0) gl.DeleteProgram(program);
  }
};

// Four corners per wall, in face_index order, each with its wall coordinates: the corner's q (scene.h)
// has components of exactly +-1, so face_st of wall F at q is exact.
std::array<float, 6 * 4 * kFloatsPerVertex> wall_vertices(const Room& room) {
  std::array<float, 6 * 4 * kFloatsPerVertex> v{};
  size_t k = 0;
  for (CubeFace f : kAllCubeFaces) {
    const int axis = face_axis(f);
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    for (int corner = 0; corner < 4; ++corner) {
      glm::vec3 q(0.0f);
      q[axis] = face_is_positive(f) ? 1.0f : -1.0f;
      q[a] = (corner & 1) ? 1.0f : -1.0f;
      q[b] = (corner & 2) ? 1.0f : -1.0f;
      const glm::vec3 p = glm::mix(room.min, room.max, (q + 1.0f) * 0.5f);
      const glm::vec2 st = face_st(f, q);
      for (float x : {p.x, p.y, p.z, st.x, st.y}) v[k++] = x;
    }
  }
  return v;
}

std::array<GLushort, 36> wall_indices() {
  std::array<GLushort, 36> idx{};
  for (GLushort w = 0; w < 6; ++w) {
    const GLushort o = static_cast<GLushort>(w * 4);
    // Corners 0..3 are (-,-), (+,-), (-,+), (+,+) in the wall's two other axes.
    const std::array<GLushort, 6> quad = {o, static_cast<GLushort>(o + 1), static_cast<GLushort>(o + 3),
                                          o, static_cast<GLushort>(o + 3), static_cast<GLushort>(o + 2)};
    std::copy(quad.begin(), quad.end(), idx.begin() + w * 6);
  }
  return idx;
}

// Near and far distances along a face's axis that hold every wall point the face can see. A point in
// a face's 90-degree frustum at axis distance w is at most sqrt(3) w from the centre, and at least the
// distance to the nearest wall plane, so half that distance is safely near.
void capture_planes(const Room& room, float& near_plane, float& far_plane) {
  const glm::vec3 c = room.capture_centre;
  const glm::vec3 lo = c - room.min, hi = room.max - c;
  const float nearest = std::min({lo.x, lo.y, lo.z, hi.x, hi.y, hi.z});
  near_plane = 0.5f * nearest;
  far_plane = glm::length(glm::max(lo, hi)) * 1.01f;
}

std::string str(int v) { return std::to_string(v); }

}  // namespace

glm::mat4 cube_face_view_projection(CubeFace f, glm::vec3 centre, float near_plane, float far_plane) {
  const float sign = face_is_positive(f) ? 1.0f : -1.0f;
  const float a = (far_plane + near_plane) / (far_plane - near_plane);
  const float b = -2.0f * far_plane * near_plane / (far_plane - near_plane);
  glm::mat4 m(0.0f);
  for (int k = 0; k < 3; ++k) {
    glm::vec3 e(0.0f);
    e[k] = 1.0f;
    const glm::vec3 sct = face_sc_tc_ma(f, e);        // the table is linear: its value on each axis is a column
    const float w = k == face_axis(f) ? sign : 0.0f;  // |ma| inside the face's cone
    m[k] = glm::vec4(sct.x, sct.y, a * w, w);
  }
  // Relative to the capture centre: clip = L (p - centre), plus the depth offset.
  m[3] = -(m * glm::vec4(centre, 0.0f)) + glm::vec4(0.0f, 0.0f, b, 0.0f);
  return m;
}

Result<CubeFaces> capture_room_faces(Context& context, const Scene& scene, int face_size) {
  CubeFaces faces;
  if (Status s = capture_room_faces(context, scene, face_size, FaceMask().set(), faces); !s) return s.error();
  return faces;
}

Status capture_room_faces(Context& context, const Scene& scene, int face_size, FaceMask which, CubeFaces& faces) {
  if (Status s = validate_scene(scene); !s) return s;
  if (face_size < 1 || face_size > AtlasLayout::kMaxFaceSize)
    return Error{"room capture: face size " + str(face_size) + " is outside [1, " + str(AtlasLayout::kMaxFaceSize) +
                 "]"};
  if (which.none()) return ok_status();  // nothing to render: no GL objects either
  if (Status s = context.make_current(); !s) return s;
  const GlApi& gl = context.gl();
  CaptureObjects objects(gl);

  GLint max_texture = 0;
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_texture);
  for (CubeFace f : kAllCubeFaces) {
    const Image& wall = scene.walls[static_cast<size_t>(face_index(f))];
    if (wall.width > max_texture || wall.height > max_texture)
      return Error{"room capture: wall " + std::string(face_name(f)) + " texture " + str(wall.width) + "x" +
                   str(wall.height) + " exceeds GL_MAX_TEXTURE_SIZE " + str(max_texture)};
  }

  Result<GLuint> program = build_program(gl, "room-capture", kWallVertex, kWallFragment,
                                         {{shaders::kAttrPosition, "a_position"}, {shaders::kAttrUv, "a_uv"}});
  if (!program) return program.error();
  objects.program = program.value();

  // Wall images go up as they are: their row 0 is t = 0, which is texture row 0 (cube_face.h).
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.ActiveTexture(GL_TEXTURE0);
  for (size_t i = 0; i < objects.walls.size(); ++i) {
    const Image& wall = scene.walls[i];
    gl.GenTextures(1, &objects.walls[i]);
    gl.BindTexture(GL_TEXTURE_2D, objects.walls[i]);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, wall.width, wall.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, wall.rgba.data());
    set_environment_sampling(gl, GL_TEXTURE_2D, false, 1);  // bilinear, clamped: sample_bilinear's lookup
  }

  const auto vertices = wall_vertices(scene.room);
  const auto indices = wall_indices();
  gl.GenBuffers(1, &objects.vbo);
  gl.GenBuffers(1, &objects.ibo);
  gl.BindBuffer(GL_ARRAY_BUFFER, objects.vbo);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof vertices, vertices.data(), GL_STATIC_DRAW);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, objects.ibo);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof indices, indices.data(), GL_STATIC_DRAW);
  if (Status s = check_gl(gl, "room capture: creating textures and buffers"); !s) return s;

  if (Status s = objects.target.create(gl, face_size, face_size); !s)
    return Error{"room capture: " + s.error().message};

  for (GLuint a = 0; a <= shaders::kAttrReflection; ++a) gl.DisableVertexAttribArray(a);
  constexpr GLsizei stride = kFloatsPerVertex * sizeof(float);
  gl.VertexAttribPointer(shaders::kAttrPosition, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  gl.VertexAttribPointer(shaders::kAttrUv, 2, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(3 * sizeof(float)));
  gl.EnableVertexAttribArray(shaders::kAttrPosition);
  gl.EnableVertexAttribArray(shaders::kAttrUv);
  gl.UseProgram(objects.program);
  gl.Uniform1i(gl.GetUniformLocation(objects.program, "u_wall"), 0);
  const GLint view_proj = gl.GetUniformLocation(objects.program, "u_view_proj");

  float near_plane = 0.0f, far_plane = 0.0f;
  capture_planes(scene.room, near_plane, far_plane);
  gl.Disable(GL_CULL_FACE);  // the table's projection mirrors, and walls are seen from inside anyway
  gl.Disable(GL_BLEND);
  gl.Enable(GL_DEPTH_TEST);  // a convex box needs none from inside; kept so rounding at edges cannot matter
  gl.DepthFunc(GL_LESS);
  gl.DepthMask(GL_TRUE);
  gl.ClearColor(0.0f, 0.0f, 0.0f, 1.0f);

  CubeFaces rendered;  // moved into `faces` once every requested face is read: a failure changes none
  for (CubeFace f : kAllCubeFaces) {
    if (!which.test(static_cast<size_t>(face_index(f)))) continue;  // left as the caller has it
    objects.target.bind(gl);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const glm::mat4 m = cube_face_view_projection(f, scene.room.capture_centre, near_plane, far_plane);
    gl.UniformMatrix4fv(view_proj, 1, GL_FALSE, &m[0][0]);
    for (GLuint w = 0; w < 6; ++w) {
      gl.BindTexture(GL_TEXTURE_2D, objects.walls[w]);
      gl.DrawElements(GL_TRIANGLES, 6, GL_UNSIGNED_SHORT,
                      reinterpret_cast<const void*>(static_cast<size_t>(w) * 6 * sizeof(GLushort)));
    }
    if (Status s = check_gl(gl, std::string("room capture: drawing face ") + std::string(face_name(f))); !s) return s;
    // GL's row 0 is the bottom, which is t = 0 of a face: no flip.
    if (Status s = objects.target.read(gl, rendered[static_cast<size_t>(face_index(f))],
                                       OffscreenTarget::RowOrder::BottomFirst);
        !s)
      return s;
  }
  for (size_t i = 0; i < faces.size(); ++i)
    if (which.test(i)) faces[i] = std::move(rendered[i]);
  return ok_status();
}

}  // namespace envmap::gl
