// The names of wire values, as SPEC.md spells them (for logs, error details and command lines).
#include "common/enum_names.h"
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
  static constexpr EnumName<TextureFilter> names[] = {{TextureFilter::Default, "default"},
                                                      {TextureFilter::Bilinear, "bilinear"},
                                                      {TextureFilter::Trilinear, "trilinear"}};
  return name_of(names, filter);
}

std::string_view quality_preset_name(QualityPreset preset) {
  static constexpr EnumName<QualityPreset> names[] = {{QualityPreset::Default, "default"},
                                                      {QualityPreset::Fast, "fast"},
                                                      {QualityPreset::Balanced, "balanced"},
                                                      {QualityPreset::Reference, "reference"}};
  return name_of(names, preset);
}

std::string_view projection_name(Projection projection) {
  static constexpr EnumName<Projection> names[] = {
      {Projection::Default, "default"}, {Projection::Infinite, "infinite"}, {Projection::Box, "box"}};
  return name_of(names, projection);
}

std::string_view atlas_layout_name(AtlasLayout layout) {
  static constexpr EnumName<AtlasLayout> names[] = {
      {AtlasLayout::Grid3x2, "3x2"}, {AtlasLayout::Strip6x1, "6x1"}, {AtlasLayout::HorizontalCross, "cross"}};
  return name_of(names, layout);
}

bool is_known_message_type(uint16_t value) { return message_type_name(static_cast<MessageType>(value)) != "unknown"; }

std::string_view error_code_name(ErrorCode code) {
  static constexpr EnumName<ErrorCode> names[] = {{ErrorCode::BadMagic, "bad_magic"},
                                                  {ErrorCode::UnsupportedFrameVersion, "unsupported_frame_version"},
                                                  {ErrorCode::FrameTooLarge, "frame_too_large"},
                                                  {ErrorCode::MisalignedBodyLength, "misaligned_body_length"},
                                                  {ErrorCode::UnknownMessageType, "unknown_message_type"},
                                                  {ErrorCode::WrongDirection, "wrong_direction"},
                                                  {ErrorCode::TruncatedBody, "truncated_body"},
                                                  {ErrorCode::TrailingBytes, "trailing_bytes"},
                                                  {ErrorCode::InvalidFlags, "invalid_flags"},
                                                  {ErrorCode::InvalidField, "invalid_field"},
                                                  {ErrorCode::NonFiniteFloat, "non_finite_float"},
                                                  {ErrorCode::LimitExceeded, "limit_exceeded"},
                                                  {ErrorCode::InvalidRequestId, "invalid_request_id"},
                                                  {ErrorCode::UnsupportedVersion, "unsupported_version"},
                                                  {ErrorCode::HelloRequired, "hello_required"},
                                                  {ErrorCode::HelloRepeated, "hello_repeated"},
                                                  {ErrorCode::UnknownMeshId, "unknown_mesh_id"},
                                                  {ErrorCode::StaleMeshId, "stale_mesh_id"},
                                                  {ErrorCode::UnsupportedMode, "unsupported_mode"},
                                                  {ErrorCode::UnsupportedFormat, "unsupported_format"},
                                                  {ErrorCode::UnsupportedDelivery, "unsupported_delivery"},
                                                  {ErrorCode::ImageDecodeFailed, "image_decode_failed"},
                                                  {ErrorCode::NotReady, "not_ready"},
                                                  {ErrorCode::Busy, "busy"},
                                                  {ErrorCode::Superseded, "superseded"},
                                                  {ErrorCode::ShuttingDown, "shutting_down"},
                                                  {ErrorCode::OverBudget, "over_budget"},
                                                  {ErrorCode::NotOwner, "not_owner"},
                                                  {ErrorCode::TimedOut, "timed_out"},
                                                  {ErrorCode::Internal, "internal"}};
  return name_of(names, code);
}

bool is_known_error_code(uint32_t value) { return error_code_name(static_cast<ErrorCode>(value)) != "unknown"; }

bool is_framing_error(ErrorCode code) { return static_cast<uint32_t>(code) >= 1 && static_cast<uint32_t>(code) <= 15; }

std::string_view render_mode_name(RenderMode mode) {
  static constexpr EnumName<RenderMode> names[] = {ENVMAP_RENDER_MODES(ENVMAP_RENDER_MODE_NAME)};
  return name_of(names, mode);
}

std::string_view image_format_name(ImageFormat format) {
  static constexpr EnumName<ImageFormat> names[] = {{ImageFormat::RawRgba8, "raw-rgba8"},
                                                    {ImageFormat::Png, "png"},
                                                    {ImageFormat::RadianceHdr, "radiance-hdr"},
                                                    {ImageFormat::OpenExr, "openexr"}};
  return name_of(names, format);
}

std::string_view backend_name(Backend backend) {
  static constexpr EnumName<Backend> names[] = {{Backend::EglDevice, "egl-device"},
                                                {Backend::EglGbm, "egl-gbm"},
                                                {Backend::EglSurfaceless, "egl-surfaceless"},
                                                {Backend::OsMesa, "osmesa"}};
  return name_of(names, backend);
}

std::string_view backend_request_name(BackendRequest request) {
  switch (request) {
    case BackendRequest::Auto: return "auto";
    case BackendRequest::None: return "none";
    default: return backend_name(static_cast<Backend>(request));  // the first four are Backend's
  }
}

}  // namespace envmap::protocol
