// Appends little-endian fields to a frame body. Private to the library.
//
// Bytes are written by shifts, not by copying host integers, so the encoding is the same on any host.
#pragma once

#include <bit>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "protocol/types.h"

namespace envmap::protocol::detail {

class WireWriter {
 public:
  explicit WireWriter(std::vector<uint8_t>& out) : out_(out), start_(out.size()) {}

  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void f32(float v) { u32(std::bit_cast<uint32_t>(v)); }
  void boolean(bool v) { u32(v ? 1u : 0u); }
  template <class E>
  void enumeration(E v) {
    u32(static_cast<uint32_t>(v));
  }
  void vec3(const Vec3f& v) {
    f32(v.x);
    f32(v.y);
    f32(v.z);
  }
  void vec2(const Vec2f& v) {
    f32(v.x);
    f32(v.y);
  }
  void mat4(const Mat4f& m) {
    for (float f : m.m) f32(f);
  }
  void bytes(std::span<const uint8_t> b) { out_.insert(out_.end(), b.begin(), b.end()); }
  void text(std::string_view s) { out_.insert(out_.end(), s.begin(), s.end()); }
  // Zeros up to the next multiple of 8 of the body offset: every array and string ends aligned.
  void pad8() {
    while ((out_.size() - start_) % 8 != 0) out_.push_back(0);
  }
  size_t body_size() const { return out_.size() - start_; }

 private:
  std::vector<uint8_t>& out_;
  size_t start_;
};

}  // namespace envmap::protocol::detail
