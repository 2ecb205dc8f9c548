// hello_reply's version 2 fields, requested_backend and backend_fallback_reason (SPEC.md §5.12): where
// they sit, that the layout follows the message's own version field, that version 1 stays as it was,
// and the rules that tie the reason to the backends.
#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

using testing::body_at;
using testing::frame_of;
using testing::put_u32;

HelloReply fallback_reply() {
  HelloReply r = testing::first_sample<HelloReply>();
  r.version = 2;
  r.capabilities.active_backend = Backend::EglSurfaceless;
  r.capabilities.requested_backend = BackendRequest::EglGbm;
  r.capabilities.backend_fallback_reason = "egl-gbm: no DRM render node under /dev/dri (not on this machine)";
  return r;
}

// The decoder's error code for `bytes`, nothing when they decode.
std::optional<ErrorCode> decode_code(const std::vector<uint8_t>& bytes) {
  DecodeResult<Message> d = decode_message(frame_of(bytes));
  if (d.ok()) return std::nullopt;
  return d.error().code;
}

TEST(HelloReplyV2, RoundTripsWhateverVersionTheDecoderIsGiven) {
  const HelloReply reply = fallback_reply();
  const std::vector<uint8_t> bytes = encode(reply, 1);
  for (uint32_t connection_version : {1u, 2u}) {
    DecodeResult<Message> d = decode_message(frame_of(bytes), Limits{}, connection_version);
    ASSERT_TRUE(d.ok()) << d.error().detail;
    EXPECT_EQ(std::get<HelloReply>(d.value()), reply);
  }
  EXPECT_EQ(encode(std::get<HelloReply>(decode_message(frame_of(bytes)).value()), 1), bytes) << "canonical";
}

TEST(HelloReplyV2, FieldsSitAfterTheLimitsAndTheReasonLast) {
  const HelloReply reply = fallback_reply();
  const std::vector<uint8_t> bytes = encode(reply, 1);
  auto u32_at = [&](size_t body_offset) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4; ++i) v |= uint32_t{bytes.at(body_at(body_offset) + i)} << (8 * i);
    return v;
  };
  EXPECT_EQ(u32_at(64), static_cast<uint32_t>(BackendRequest::EglGbm));
  EXPECT_EQ(u32_at(68), reply.capabilities.backend_fallback_reason.size());
  const std::string& reason = reply.capabilities.backend_fallback_reason;
  ASSERT_GE(bytes.size(), reason.size());
  EXPECT_EQ(std::string(bytes.end() - static_cast<ptrdiff_t>(reason.size()), bytes.end()), reason)
      << "64 bytes: no padding";
  // Without a fallback the version 2 body is the version 1 body plus 8 bytes.
  HelloReply plain = reply;
  plain.capabilities.requested_backend = BackendRequest::Auto;
  plain.capabilities.backend_fallback_reason.clear();
  HelloReply v1 = plain;
  v1.version = 1;
  plain.version = 2;
  EXPECT_EQ(encode(plain, 1).size(), encode(v1, 1).size() + 8);
}

TEST(HelloReplyV2, VersionOneHasNoPlaceForThem) {
  HelloReply v1 = testing::first_sample<HelloReply>();
  ASSERT_EQ(v1.version, 1u);
  EXPECT_FALSE(validate(v1).has_value());
  v1.capabilities.requested_backend = BackendRequest::EglGbm;
  EXPECT_TRUE(validate(v1).has_value());
  v1.capabilities.requested_backend = BackendRequest::Auto;
  v1.capabilities.backend_fallback_reason = "osmesa: broken";
  EXPECT_TRUE(validate(v1).has_value());
}

TEST(HelloReplyV2, TheReasonAgreesWithTheBackends) {
  HelloReply r = fallback_reply();
  EXPECT_FALSE(validate(r).has_value());
  r.capabilities.backend_fallback_reason.clear();  // egl-gbm asked for, egl-surfaceless runs, no reason
  EXPECT_EQ(validate(r)->code, ErrorCode::InvalidField);
  r.capabilities.requested_backend = BackendRequest::EglSurfaceless;  // the one asked for runs
  EXPECT_FALSE(validate(r).has_value());
  r.capabilities.backend_fallback_reason = "egl-surfaceless: fine";
  EXPECT_EQ(validate(r)->code, ErrorCode::InvalidField);
  r.capabilities.requested_backend = BackendRequest::Auto;  // auto: with or without a reason
  EXPECT_FALSE(validate(r).has_value());
  r.capabilities.backend_fallback_reason.clear();
  EXPECT_FALSE(validate(r).has_value());
  r.capabilities.requested_backend = BackendRequest::None;
  EXPECT_FALSE(validate(r).has_value());
  r.capabilities.backend_fallback_reason = "none: ?";
  EXPECT_EQ(validate(r)->code, ErrorCode::InvalidField);
}

TEST(HelloReplyV2, HostileBytesAreRefused) {
  const std::vector<uint8_t> good = encode(fallback_reply(), 1);
  std::vector<uint8_t> bad = good;
  put_u32(bad, body_at(64), kBackendRequestCount);  // no such requested_backend
  EXPECT_EQ(decode_code(bad), ErrorCode::InvalidField);
  bad = good;
  put_u32(bad, body_at(68), 5000);  // reason longer than max_string_bytes (4096)
  EXPECT_TRUE(decode_code(bad).has_value());
  bad = good;
  put_u32(bad, body_at(68), 63);  // one byte short: the last byte is then padding that is not zero
  EXPECT_TRUE(decode_code(bad).has_value());
  bad = good;
  bad.back() = 0xFF;  // not UTF-8
  EXPECT_EQ(decode_code(bad), ErrorCode::InvalidField);
  // A version 1 body followed by the version 2 fields' bytes: trailing bytes for version 1.
  bad = good;
  put_u32(bad, body_at(0), 1);
  EXPECT_TRUE(decode_code(bad).has_value());
}

}  // namespace
}  // namespace envmap::protocol
