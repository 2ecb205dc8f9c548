#include "protocol/body_limits.h"

#include <string>

#include "protocol/messages.h"
#include "protocol/wire_schema.h"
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
  const auto message = static_cast<MessageType>(type);
  switch (message) {
    case MessageType::Hello:  // the fixed part, then client_name
      return fixed_body_size(message, kMaxProtocolVersion) + detail::align8(limits.max_string_bytes);
    // The fixed part alone, in the newest layout (render and get_uvs grew in version 3).
    case MessageType::SelectScene:
    case MessageType::Render:
    case MessageType::GetUvs:
    case MessageType::GetStats:
    case MessageType::Ping:
    case MessageType::ReleaseMesh:
    case MessageType::ReleaseFrame:
    case MessageType::GetResources:
    case MessageType::KeepMesh:
    case MessageType::GetAtlas:
    case MessageType::Subscribe: return fixed_body_size(message, kMaxProtocolVersion);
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
