// A UV buffer written out for other programs (binary) or for people and viewers (OBJ, JSON).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "protocol/messages.h"

namespace envmapctl {

// The uv_buffer message body as version 1 lays it out (SPEC.md §5.9: little-endian, 128-byte fixed
// part, then vertices of 48 bytes, then u32 indices, each padded to 8), without the frame header.
std::vector<uint8_t> uv_buffer_binary(const envmap::protocol::UvBufferReply& uvs);
// Wavefront OBJ: v (world position), vn, vt (atlas u, v: the affine ones, or uvq divided by q for a
// projective-only buffer), one group per cube face.
std::string uv_buffer_obj(const envmap::protocol::UvBufferReply& uvs);
// One JSON object: the fixed fields, the counters, the face ranges, the vertices and the indices.
std::string uv_buffer_json(const envmap::protocol::UvBufferReply& uvs);

}  // namespace envmapctl
