// Conversions between the protocol's plain wire types and the geometry/GL types, at the daemon's
// edge (the protocol library depends on nothing, so it has its own vectors and enums).
#pragma once

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "geometry/atlas_layout.h"
#include "geometry/scene.h"
#include "geometry/uv_buffer.h"
#include "gl/render_mode.h"
#include "protocol/messages.h"

namespace envmap::server {

inline glm::vec3 to_glm(protocol::Vec3f v) { return {v.x, v.y, v.z}; }
glm::mat4 to_glm(const protocol::Mat4f& m);  // both column-major

gl::RenderMode to_gl(protocol::RenderMode mode);
protocol::RenderMode to_wire(gl::RenderMode mode);
AtlasArrangement to_geometry(protocol::AtlasLayout layout);
protocol::AtlasLayout to_wire(AtlasArrangement arrangement);

// The Pose of a render request (its size is checked against the limits by the decoder).
Pose pose_of(const protocol::Render& render);

// Fills `out` (its vectors' storage is reused) from a UV buffer, keeping only the UV kind asked for.
void fill_uv_reply(const UvBuffer& buffer, protocol::UvKind kind, protocol::UvBufferReply& out);

}  // namespace envmap::server
