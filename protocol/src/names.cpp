// The names of wire values, as SPEC.md spells them (for logs, error details and command lines).
#include "protocol/errors.h"
#include "protocol/frame.h"
#include "protocol/messages.h"

namespace envmap::protocol {

std::string_view message_type_name(MessageType type) {
  switch (type) {
#define ENVMAP_MESSAGE_NAME(Enumerator, value, wire, Struct, since) \
  case MessageType::Enumerator: return #wire;
    ENVMAP_PROTOCOL_MESSAGES(ENVMAP_MESSAGE_NAME)
#undef ENVMAP_MESSAGE_NAME
  }
  return "unknown";
}

uint32_t message_first_version(MessageType type) {
  switch (type) {
#define ENVMAP_MESSAGE_SINCE(Enumerator, value, wire, Struct, since) \
  case MessageType::Enumerator: return since;
    ENVMAP_PROTOCOL_MESSAGES(ENVMAP_MESSAGE_SINCE)
#undef ENVMAP_MESSAGE_SINCE
  }
  return 0;
}

std::string_view texture_filter_name(TextureFilter filter) {
  switch (filter) {
    case TextureFilter::Default: return "default";
    case TextureFilter::Bilinear: return "bilinear";
    case TextureFilter::Trilinear: return "trilinear";
  }
  return "unknown";
}

std::string_view atlas_layout_name(AtlasLayout layout) {
  switch (layout) {
    case AtlasLayout::Grid3x2: return "3x2";
    case AtlasLayout::Strip6x1: return "6x1";
    case AtlasLayout::HorizontalCross: return "cross";
  }
  return "unknown";
}

bool is_known_message_type(uint16_t value) { return message_type_name(static_cast<MessageType>(value)) != "unknown"; }

std::string_view error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::BadMagic: return "bad_magic";
    case ErrorCode::UnsupportedFrameVersion: return "unsupported_frame_version";
    case ErrorCode::FrameTooLarge: return "frame_too_large";
    case ErrorCode::MisalignedBodyLength: return "misaligned_body_length";
    case ErrorCode::UnknownMessageType: return "unknown_message_type";
    case ErrorCode::WrongDirection: return "wrong_direction";
    case ErrorCode::TruncatedBody: return "truncated_body";
    case ErrorCode::TrailingBytes: return "trailing_bytes";
    case ErrorCode::InvalidFlags: return "invalid_flags";
    case ErrorCode::InvalidField: return "invalid_field";
    case ErrorCode::NonFiniteFloat: return "non_finite_float";
    case ErrorCode::LimitExceeded: return "limit_exceeded";
    case ErrorCode::InvalidRequestId: return "invalid_request_id";
    case ErrorCode::UnsupportedVersion: return "unsupported_version";
    case ErrorCode::HelloRequired: return "hello_required";
    case ErrorCode::HelloRepeated: return "hello_repeated";
    case ErrorCode::UnknownMeshId: return "unknown_mesh_id";
    case ErrorCode::StaleMeshId: return "stale_mesh_id";
    case ErrorCode::UnsupportedMode: return "unsupported_mode";
    case ErrorCode::UnsupportedFormat: return "unsupported_format";
    case ErrorCode::UnsupportedDelivery: return "unsupported_delivery";
    case ErrorCode::ImageDecodeFailed: return "image_decode_failed";
    case ErrorCode::NotReady: return "not_ready";
    case ErrorCode::Busy: return "busy";
    case ErrorCode::Superseded: return "superseded";
    case ErrorCode::ShuttingDown: return "shutting_down";
    case ErrorCode::OverBudget: return "over_budget";
    case ErrorCode::NotOwner: return "not_owner";
    case ErrorCode::TimedOut: return "timed_out";
    case ErrorCode::Internal: return "internal";
  }
  return "unknown";
}

bool is_known_error_code(uint32_t value) { return error_code_name(static_cast<ErrorCode>(value)) != "unknown"; }

bool is_framing_error(ErrorCode code) { return static_cast<uint32_t>(code) >= 1 && static_cast<uint32_t>(code) <= 15; }

std::string_view render_mode_name(RenderMode mode) {
  switch (mode) {
    case RenderMode::Atlas: return "atlas";
    case RenderMode::AtlasProj: return "atlas-proj";
    case RenderMode::CubemapVertex: return "cubemap-vertex";
    case RenderMode::CubemapPixel: return "cubemap-pixel";
    case RenderMode::Spheremap: return "spheremap";
    case RenderMode::Raytrace: return "raytrace";
  }
  return "unknown";
}

std::string_view image_format_name(ImageFormat format) {
  switch (format) {
    case ImageFormat::RawRgba8: return "raw-rgba8";
    case ImageFormat::Png: return "png";
    case ImageFormat::RadianceHdr: return "radiance-hdr";
    case ImageFormat::OpenExr: return "openexr";
  }
  return "unknown";
}

std::string_view backend_name(Backend backend) {
  switch (backend) {
    case Backend::EglDevice: return "egl-device";
    case Backend::EglGbm: return "egl-gbm";
    case Backend::EglSurfaceless: return "egl-surfaceless";
    case Backend::OsMesa: return "osmesa";
  }
  return "unknown";
}

std::string_view backend_request_name(BackendRequest request) {
  switch (request) {
    case BackendRequest::Auto: return "auto";
    case BackendRequest::None: return "none";
    default: return backend_name(static_cast<Backend>(request));  // the first four are Backend's
  }
}

}  // namespace envmap::protocol
