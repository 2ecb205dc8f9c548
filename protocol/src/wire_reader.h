// Reads little-endian fields from a frame body with every access bounds-checked. Private.
//
// The first failure is kept and later reads return zeros, so a parser can read a run of fixed
// fields and check once; anything that allocates checks ok() first. Sizes are computed in 64 bits
// by the callers (checked_size) so a count near 2^32 cannot wrap a product.
#pragma once

#include <bit>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "protocol/errors.h"
#include "protocol/types.h"

namespace envmap::protocol::detail {

class WireReader {
 public:
  WireReader(std::span<const uint8_t> body, std::string_view message_name) : body_(body), message_name_(message_name) {}

  bool ok() const { return !error_.has_value(); }
  const MessageError& error() const { return *error_; }
  uint64_t offset() const { return pos_; }
  uint64_t remaining() const { return body_.size() - pos_; }
  std::string_view message_name() const { return message_name_; }

  // Records the first failure only: later ones are consequences of it.
  void fail(ErrorCode code, std::string detail) {
    if (!error_) error_ = MessageError{code, std::string(message_name_) + ": " + std::move(detail)};
  }
  // Takes the failure of a reader over part of this body (select_scene's parameter words), unless
  // this one failed first.
  void adopt(const MessageError& error) {
    if (!error_) error_ = error;
  }

  uint32_t u32() {
    const uint8_t* p = take(4, "u32");
    if (!p) return 0;
    return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
  }
  uint64_t u64() {
    const uint64_t lo = u32();
    const uint64_t hi = u32();
    return lo | hi << 32;
  }
  float f32() { return std::bit_cast<float>(u32()); }
  Vec3f vec3() {
    const float x = f32(), y = f32();
    return {x, y, f32()};
  }
  Vec2f vec2() {
    const float x = f32();
    return {x, f32()};
  }
  Mat4f mat4() {
    Mat4f m;
    for (float& f : m.m) f = f32();
    return m;
  }
  // A u32 that must be 0 or 1 (one canonical encoding per value).
  bool boolean(std::string_view field) {
    const uint32_t v = u32();
    if (v > 1) fail(ErrorCode::InvalidField, std::string(field) + " = " + std::to_string(v) + " is not 0 or 1");
    return v == 1;
  }
  // A u32 that must be below `count`, the number of values of enum E.
  template <class E>
  E enumeration(std::string_view field, uint32_t count) {
    const uint32_t v = u32();
    if (ok() && v >= count)
      fail(ErrorCode::InvalidField, std::string(field) + " = " + std::to_string(v) + " is not a known value");
    return static_cast<E>(v < count ? v : 0);
  }
  void reserved_u32(std::string_view field) {
    const uint32_t v = u32();
    if (v != 0) fail(ErrorCode::InvalidField, std::string(field) + " is reserved and must be 0");
  }

  // `n` bytes, or an empty span and TruncatedBody.
  std::span<const uint8_t> bytes(uint64_t n, std::string_view what) {
    const uint8_t* p = take(n, what);
    return p ? std::span<const uint8_t>(p, static_cast<size_t>(n)) : std::span<const uint8_t>{};
  }
  // Checks that `n` more bytes exist without consuming them (before allocating for them).
  bool has(uint64_t n, std::string_view what) {
    if (ok() && n > remaining())
      fail(ErrorCode::TruncatedBody, std::string(what) + " needs " + std::to_string(n) + " bytes at offset " +
                                         std::to_string(pos_) + ", the body has " + std::to_string(remaining()));
    return ok();
  }
  // Skips zero padding to the next multiple of 8; non-zero padding is invalid (canonical encoding).
  void pad8(std::string_view after) {
    while (ok() && pos_ % 8 != 0) {
      const uint8_t* p = take(1, "padding");
      if (p && *p != 0) fail(ErrorCode::InvalidField, "padding after " + std::string(after) + " is not zero");
    }
  }
  // The body must end exactly here.
  void finish() {
    if (ok() && pos_ != body_.size())
      fail(ErrorCode::TrailingBytes,
           std::to_string(body_.size() - pos_) + " bytes after the message's end at offset " + std::to_string(pos_));
  }

 private:
  const uint8_t* take(uint64_t n, std::string_view what) {
    if (!ok()) return nullptr;
    if (n > remaining()) {
      fail(ErrorCode::TruncatedBody, std::string(what) + " at offset " + std::to_string(pos_) + " needs " +
                                         std::to_string(n) + " bytes, " + std::to_string(remaining()) + " remain");
      return nullptr;
    }
    const uint8_t* p = body_.data() + pos_;
    pos_ += n;
    return p;
  }

  std::span<const uint8_t> body_;
  std::string_view message_name_;
  uint64_t pos_ = 0;
  std::optional<MessageError> error_;
};

// n rounded up to a multiple of 8: the size an array or string takes with its padding.
inline constexpr uint64_t align8(uint64_t n) { return (n + 7) & ~uint64_t{7}; }

// a * b, or nothing when the product does not fit in 64 bits.
inline std::optional<uint64_t> checked_mul(uint64_t a, uint64_t b) {
  uint64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
  return r;
}

}  // namespace envmap::protocol::detail
