// Building error messages from decoder failures.
#include "protocol/codec.h"

namespace envmap::protocol {

namespace {

// Cuts `text` to at most `max_bytes` without splitting a UTF-8 sequence (details are mostly ASCII, but
// they quote client names).
std::string cut_utf8(std::string text, size_t max_bytes) {
  if (text.size() <= max_bytes) return text;
  size_t end = max_bytes;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;  // a continuation byte
  text.resize(end);
  return text;
}

}  // namespace

ErrorReply make_error_reply(const MessageError& error, uint16_t failed_type, const Limits& limits) {
  return ErrorReply{error.code, failed_type, cut_utf8(error.detail, limits.max_string_bytes)};
}

ErrorReply make_error_reply(const FramingError& error, const Limits& limits) {
  // The broken frame's type cannot be trusted, so it is not reported.
  return ErrorReply{error.code, 0, cut_utf8(error.detail, limits.max_string_bytes)};
}

}  // namespace envmap::protocol
