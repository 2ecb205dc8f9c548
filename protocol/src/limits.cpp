#include "protocol/limits.h"

#include <algorithm>

namespace envmap::protocol {

namespace {

struct LimitField {
  const char* name;
  uint32_t Limits::*member;
  uint32_t floor;
};

// One table drives both operations so a new limit cannot be forgotten in one of them.
constexpr LimitField kFields[] = {
    {"max_frame_bytes", &Limits::max_frame_bytes, kMinFrameBytesLimit},
    {"max_string_bytes", &Limits::max_string_bytes, kMinStringBytesLimit},
    {"max_image_dimension", &Limits::max_image_dimension, 1},
    {"max_mesh_vertices", &Limits::max_mesh_vertices, 3},
    {"max_mesh_indices", &Limits::max_mesh_indices, 3},
    {"max_scene_triangles", &Limits::max_scene_triangles, 1},
    {"max_uv_vertices", &Limits::max_uv_vertices, 0},
    {"max_uv_indices", &Limits::max_uv_indices, 0},
};

}  // namespace

Limits Limits::lowered_to(const Limits& other) const {
  Limits result = *this;
  for (const LimitField& f : kFields) result.*f.member = std::min(this->*f.member, other.*f.member);
  return result;
}

std::optional<std::string> Limits::check() const {
  const Limits ceiling = protocol_maximum();
  for (const LimitField& f : kFields) {
    const uint32_t value = this->*f.member;
    if (value < f.floor || value > ceiling.*f.member)
      return std::string(f.name) + " = " + std::to_string(value) + " is outside [" + std::to_string(f.floor) + ", " +
             std::to_string(ceiling.*f.member) + "]";
  }
  return std::nullopt;
}

}  // namespace envmap::protocol
