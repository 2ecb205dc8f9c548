#include "server/wire_convert.h"

#include <cstring>

namespace envmap::server {

glm::mat4 to_glm(const protocol::Mat4f& m) {
  glm::mat4 out;
  static_assert(sizeof(out) == sizeof(m.m));
  std::memcpy(&out[0][0], m.m.data(), sizeof out);
  return out;
}

// Both enums are declared from common/render_modes.h, so a mode has the same number in each; the
// asserts hold every row to it.
#define ENVMAP_SAME_RENDER_MODE(Enumerator, name) \
  static_assert(static_cast<int>(gl::RenderMode::Enumerator) == static_cast<int>(protocol::RenderMode::Enumerator));
ENVMAP_RENDER_MODES(ENVMAP_SAME_RENDER_MODE)
#undef ENVMAP_SAME_RENDER_MODE

gl::RenderMode to_gl(protocol::RenderMode mode) { return static_cast<gl::RenderMode>(mode); }

protocol::RenderMode to_wire(gl::RenderMode mode) { return static_cast<protocol::RenderMode>(mode); }

AtlasArrangement to_geometry(protocol::AtlasLayout layout) {
  switch (layout) {
    case protocol::AtlasLayout::Grid3x2: return AtlasArrangement::Grid3x2;
    case protocol::AtlasLayout::Strip6x1: return AtlasArrangement::Strip6x1;
    case protocol::AtlasLayout::HorizontalCross: return AtlasArrangement::HorizontalCross;
  }
  return AtlasArrangement::Grid3x2;
}

protocol::AtlasLayout to_wire(AtlasArrangement arrangement) {
  switch (arrangement) {
    case AtlasArrangement::Grid3x2: return protocol::AtlasLayout::Grid3x2;
    case AtlasArrangement::Strip6x1: return protocol::AtlasLayout::Strip6x1;
    case AtlasArrangement::HorizontalCross: return protocol::AtlasLayout::HorizontalCross;
  }
  return protocol::AtlasLayout::Grid3x2;
}

Pose pose_of(const protocol::Render& render) {
  Pose pose;
  pose.eye = to_glm(render.eye);
  pose.target = to_glm(render.target);
  pose.up = to_glm(render.up);
  pose.vfov_deg = render.vertical_fov_deg;
  pose.width = static_cast<int>(render.width);
  pose.height = static_cast<int>(render.height);
  return pose;
}

void fill_uv_reply(const UvBuffer& buffer, protocol::UvKind kind, protocol::UvBufferReply& out) {
  static_assert(sizeof(protocol::UvVertex) == sizeof(UvVertex));
  out.uv_kind = kind;
  out.atlas_layout = to_wire(buffer.layout.arrangement);
  out.face_size = static_cast<uint32_t>(buffer.layout.face_size);
  out.gutter = static_cast<uint32_t>(buffer.layout.gutter);
  out.vertices.resize(buffer.vertices.size());
  const bool affine = kind != protocol::UvKind::Projective;
  const bool projective = kind != protocol::UvKind::Affine;
  for (size_t i = 0; i < buffer.vertices.size(); ++i) {
    const UvVertex& v = buffer.vertices[i];
    protocol::UvVertex& w = out.vertices[i];
    w.position = {v.position.x, v.position.y, v.position.z};
    w.normal = {v.normal.x, v.normal.y, v.normal.z};
    w.uv = affine ? protocol::Vec2f{v.uv.x, v.uv.y} : protocol::Vec2f{};
    w.uvq = projective ? protocol::Vec3f{v.uvq.x, v.uvq.y, v.uvq.z} : protocol::Vec3f{};
    w.face = v.face;
  }
  out.indices.assign(buffer.indices.begin(), buffer.indices.end());
  for (size_t f = 0; f < 6; ++f) out.faces[f] = {buffer.faces[f].first_index, buffer.faces[f].index_count};
  out.counters.triangles_in = buffer.stats.triangles_in;
  out.counters.culled = buffer.stats.culled;
  out.counters.clipped = buffer.stats.clipped;
  out.counters.subdivided = buffer.stats.subdivided;
  out.counters.triangles_out = buffer.stats.triangles_out;
}

}  // namespace envmap::server
