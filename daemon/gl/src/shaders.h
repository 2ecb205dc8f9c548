// GLSL ES 1.00 sources of every program (the GLES 2 floor; desktop GL takes them through
// ARB_ES2_compatibility). Attribute locations are fixed for all programs (kAttr*).
#pragma once

#include <GLES2/gl2.h>

namespace envmap::gl::shaders {

inline constexpr GLuint kAttrPosition = 0;
inline constexpr GLuint kAttrNormal = 1;
inline constexpr GLuint kAttrUv = 2;
inline constexpr GLuint kAttrUvq = 3;
inline constexpr GLuint kAttrReflection = 4;

// The room box seen from inside: the direction from the capture centre to the wall point is what the
// cube map stores for that point, so the walls come out as the ray tracer sees them (exactly, for the
// room the faces were captured in).
inline constexpr const char* kBackgroundVertex = R"(
uniform mat4 u_view_proj;
uniform vec3 u_capture_centre;
attribute vec3 a_position;
varying vec3 v_dir;
void main() {
  v_dir = a_position - u_capture_centre;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";

inline constexpr const char* kBackgroundCubeFragment = R"(
uniform samplerCube u_cube;
varying vec3 v_dir;
void main() { gl_FragColor = vec4(textureCube(u_cube, v_dir).rgb, 1.0); }
)";

// The atlas modes keep to plain 2D texturing for the background too: the cube-face table, per pixel,
// into the face's inner rectangle of the atlas. Face origins are separate uniforms because GLSL ES
// 1.00 does not promise dynamically indexed uniform arrays in fragment shaders.
inline constexpr const char* kBackgroundAtlasFragment = R"(
uniform sampler2D u_atlas;
uniform vec2 u_face0, u_face1, u_face2, u_face3, u_face4, u_face5;  // inner-rectangle origins (uv)
uniform vec2 u_face_extent;                                          // face size (uv)
varying vec3 v_dir;
void main() {
  vec3 d = v_dir;
  vec3 a = abs(d);
  vec2 sct;
  float ma;
  vec2 origin;
  // The project's tie rule: x over y and z, y over z (cube_face.h).
  if (a.x >= a.y && a.x >= a.z) {
    ma = a.x;
    if (d.x >= 0.0) { sct = vec2(-d.z, -d.y); origin = u_face0; } else { sct = vec2(d.z, -d.y); origin = u_face1; }
  } else if (a.y >= a.z) {
    ma = a.y;
    if (d.y >= 0.0) { sct = vec2(d.x, d.z); origin = u_face2; } else { sct = vec2(d.x, -d.z); origin = u_face3; }
  } else {
    ma = a.z;
    if (d.z >= 0.0) { sct = vec2(d.x, -d.y); origin = u_face4; } else { sct = vec2(-d.x, -d.y); origin = u_face5; }
  }
  vec2 st = clamp((sct / ma + 1.0) * 0.5, 0.0, 1.0);
  gl_FragColor = vec4(texture2D(u_atlas, origin + st * u_face_extent).rgb, 1.0);
}
)";

// atlas: the paper's affine UVs; atlas-proj: (u q, v q, q) divided per pixel by texture2DProj.
inline constexpr const char* kAtlasVertex = R"(
uniform mat4 u_view_proj;
attribute vec3 a_position;
attribute vec2 a_uv;
attribute vec3 a_uvq;
varying vec2 v_uv;
varying vec3 v_uvq;
void main() {
  v_uv = a_uv;
  v_uvq = a_uvq;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";
inline constexpr const char* kAtlasAffineFragment = R"(
uniform sampler2D u_atlas;
varying vec2 v_uv;
varying vec3 v_uvq;
void main() { gl_FragColor = vec4(texture2D(u_atlas, v_uv).rgb, 1.0); }
)";
inline constexpr const char* kAtlasProjectiveFragment = R"(
uniform sampler2D u_atlas;
varying vec2 v_uv;
varying vec3 v_uvq;
void main() { gl_FragColor = vec4(texture2DProj(u_atlas, v_uvq).rgb, 1.0); }
)";

// The supersampled frame's resolve: each output pixel is the mean of the N x N samples of the
// N-times larger target that cover it (a box filter, as the ray tracer's supersampled reference
// averages its N x N rays). The samples are read at their texel centres with nearest filtering, so
// every one is taken exactly once. N is set per program (#define N, kResolveSampleDefines). The
// output pixel comes from a highp varying, not gl_FragCoord: GLSL ES 1.00 declares gl_FragCoord
// mediump, and where a driver keeps it so (llvmpipe does) the texel centres (k + 0.5) past 1024
// lose their half, so a target wider or taller than that resolved the wrong samples (at 1920x1080,
// 2x2 read lower than one sample per pixel).
inline constexpr const char* kResolveVertex = R"(
attribute vec3 a_position;
varying vec2 v_ndc;
void main() {
  v_ndc = a_position.xy;
  gl_Position = vec4(a_position.xy, 0.0, 1.0);
}
)";
inline constexpr const char* kResolveFragment = R"(
uniform sampler2D u_samples;
uniform vec2 u_texel;  // 1 / the supersampled target's size
varying vec2 v_ndc;
void main() {
  vec2 first = floor((v_ndc * 0.5 + 0.5) / (u_texel * float(N))) * float(N) + 0.5;
  vec3 sum = vec3(0.0);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) sum += texture2D(u_samples, (first + vec2(float(i), float(j))) * u_texel).rgb;
  gl_FragColor = vec4(sum / float(N * N), 1.0);
}
)";

// cubemap-vertex: reflection vectors computed per vertex on the CPU (reflection.h), interpolated.
inline constexpr const char* kCubeVertexVertex = R"(
uniform mat4 u_view_proj;
attribute vec3 a_position;
attribute vec3 a_reflection;
varying vec3 v_r;
void main() {
  v_r = a_reflection;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";
inline constexpr const char* kCubeVertexFragment = R"(
uniform samplerCube u_cube;
varying vec3 v_r;
void main() { gl_FragColor = vec4(textureCube(u_cube, v_r).rgb, 1.0); }
)";

// cubemap-pixel: reflect() per pixel from the interpolated normal, with optional box projection.
inline constexpr const char* kCubePixelVertex = R"(
uniform mat4 u_view_proj;
attribute vec3 a_position;
attribute vec3 a_normal;
varying vec3 v_pos;
varying vec3 v_normal;
void main() {
  v_pos = a_position;
  v_normal = a_normal;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";
inline constexpr const char* kCubePixelFragment = R"(
uniform samplerCube u_cube;
uniform vec3 u_eye;
uniform float u_box_enabled;
uniform vec3 u_box_min, u_box_max, u_box_centre;
varying vec3 v_pos;
varying vec3 v_normal;
// reflection.h's box_project: the direction from the capture centre to where x + t r leaves the box.
vec3 box_project(vec3 x, vec3 r) {
  // Keep every component away from zero so the slab parameters stay finite.
  vec3 safe_r = sign(r) * max(abs(r), vec3(1e-6)) + vec3(equal(r, vec3(0.0))) * 1e-6;
  vec3 t_hi = (u_box_max - x) / safe_r;
  vec3 t_lo = (u_box_min - x) / safe_r;
  vec3 t = max(t_hi, t_lo);
  float t_exit = min(min(t.x, t.y), t.z);
  return x + t_exit * r - u_box_centre;
}
void main() {
  vec3 n = normalize(v_normal);
  vec3 l = normalize(u_eye - v_pos);
  vec3 r = 2.0 * dot(n, l) * n - l;
  if (u_box_enabled > 0.5) r = box_project(v_pos, r);
  gl_FragColor = vec4(textureCube(u_cube, r).rgb, 1.0);
}
)";

// spheremap: GL_SPHERE_MAP texgen as fixed-function GL computes it, per vertex in eye space.
inline constexpr const char* kSphereVertex = R"(
uniform mat4 u_view_proj;
uniform mat4 u_view;
uniform mat3 u_view_rotation;
attribute vec3 a_position;
attribute vec3 a_normal;
varying vec2 v_st;
void main() {
  vec3 u = normalize((u_view * vec4(a_position, 1.0)).xyz);
  vec3 n = normalize(u_view_rotation * a_normal);
  vec3 r = u - 2.0 * dot(n, u) * n;
  float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
  v_st = r.xy / m + 0.5;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";
inline constexpr const char* kSphereFragment = R"(
uniform sampler2D u_sphere;
varying vec2 v_st;
void main() { gl_FragColor = vec4(texture2D(u_sphere, v_st).rgb, 1.0); }
)";

}  // namespace envmap::gl::shaders
