#include "protocol/body_limits.h"

#include <string>

#include "protocol/messages.h"
#include "wire_reader.h"

namespace envmap::protocol {

namespace {

std::string hex16(uint16_t value) {  // as the decoder names an unknown type: "0x0042"
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s = "0x";
  for (int shift = 12; shift >= 0; shift -= 4) s += kHex[(value >> shift) & 0xF];
  return s;
}

}  // namespace

std::optional<uint64_t> max_request_body_bytes(uint16_t type, const Limits& limits) {
  if (!is_known_message_type(type) || !is_request_type(type)) return std::nullopt;
  switch (static_cast<MessageType>(type)) {
    case MessageType::Hello: return 16 + detail::align8(limits.max_string_bytes);  // fixed part, client_name
    case MessageType::SelectScene: return 96;
    case MessageType::Render: return 80;   // version 3; 64 before
    case MessageType::GetUvs: return 104;  // version 3; 96 before
    case MessageType::GetStats: return 0;
    case MessageType::Ping: return 8;
    case MessageType::ReleaseMesh: return 8;
    case MessageType::ReleaseFrame: return 8;
    case MessageType::GetResources: return 0;
    case MessageType::KeepMesh: return 8;
    case MessageType::GetAtlas: return 16;
    case MessageType::Subscribe: return 8;
    // Arrays and images: no bound below the frame's own. A FrameReader has refused larger frames already.
    case MessageType::UploadMesh:
    case MessageType::UploadEnvironment:
      return limits.max_frame_bytes >= kHeaderSize ? uint64_t{limits.max_frame_bytes} - kHeaderSize : 0;
    default: return std::nullopt;  // a reply type (excluded above)
  }
}

std::optional<MessageError> check_request_body(const FrameHeader& header, const Limits& limits) {
  if (!is_known_message_type(header.type))
    return MessageError{ErrorCode::UnknownMessageType, "unknown message type " + hex16(header.type)};
  const std::string name(message_type_name(header.message_type()));
  if (!is_request_type(header.type))
    return MessageError{ErrorCode::WrongDirection, name + " is a reply, not a request"};
  const std::optional<uint64_t> ceiling = max_request_body_bytes(header.type, limits);
  if (ceiling && header.body_length > *ceiling)
    return MessageError{ErrorCode::LimitExceeded, name + ": body of " + std::to_string(header.body_length) +
                                                      " bytes exceeds the " + std::to_string(*ceiling) + " a " + name +
                                                      " can have"};
  return std::nullopt;
}

}  // namespace envmap::protocol
