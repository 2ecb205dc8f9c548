// The field rules of every message (SPEC.md §5): what the decoder applies after parsing, and what a
// sender may call to learn the peer's verdict locally. Sizes are computed in 64 bits throughout.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "protocol/codec.h"
#include "protocol/png_header.h"
#include "utf8.h"
#include "wire_reader.h"

namespace envmap::protocol {

namespace {

using detail::checked_mul;

// Collects the first failure, prefixed with the message name.
class Checker {
 public:
  explicit Checker(std::string_view message) : message_(message) {}

  bool ok() const { return !error_.has_value(); }
  std::optional<MessageError> result() && { return std::move(error_); }

  void fail(ErrorCode code, const std::string& detail) {
    if (!error_) error_ = MessageError{code, std::string(message_) + ": " + detail};
  }
  void require(bool condition, ErrorCode code, const std::string& detail) {
    if (!condition) fail(code, detail);
  }
  void finite(float v, const std::string& field) {
    if (!std::isfinite(v)) fail(ErrorCode::NonFiniteFloat, field + " is not finite");
  }
  void finite(const Vec3f& v, const std::string& field) {
    finite(v.x, field + ".x");
    finite(v.y, field + ".y");
    finite(v.z, field + ".z");
  }
  void finite(const Vec2f& v, const std::string& field) {
    finite(v.x, field + ".x");
    finite(v.y, field + ".y");
  }
  void in_range(uint64_t v, uint64_t lo, uint64_t hi, const std::string& field) {
    if (v < lo || v > hi)
      fail(ErrorCode::InvalidField,
           field + " " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  void at_most(uint64_t v, uint64_t limit, const std::string& field, const char* limit_name) {
    if (v > limit)
      fail(ErrorCode::LimitExceeded,
           field + " " + std::to_string(v) + " exceeds " + limit_name + " " + std::to_string(limit));
  }
  // For a struct built by a sender: the decoder refuses unknown values while parsing already.
  template <class E>
  void known(E value, uint32_t count, const std::string& field) {
    if (static_cast<uint32_t>(value) >= count) fail(ErrorCode::InvalidField, field + " is not a known value");
  }
  void positive(float v, const std::string& field) {
    finite(v, field);
    if (ok() && !(v > 0.0f)) fail(ErrorCode::InvalidField, field + " must be > 0");
  }
  void text(std::string_view s, const Limits& limits, const std::string& field) {
    at_most(s.size(), limits.max_string_bytes, field, "max_string_bytes");
    if (ok() && !detail::is_valid_utf8(s)) fail(ErrorCode::InvalidField, field + " is not UTF-8");
  }
  // Triangles of a built-in object: the product is checked for 64-bit overflow before the limit.
  void triangles(std::optional<uint64_t> count, const Limits& limits) {
    if (!count)
      fail(ErrorCode::LimitExceeded, "triangle count overflows 64 bits");
    else
      at_most(*count, limits.max_scene_triangles, "triangle count", "max_scene_triangles");
  }

 private:
  std::string_view message_;
  std::optional<MessageError> error_;
};

std::optional<uint64_t> mul3(uint64_t a, uint64_t b, uint64_t c) {
  const std::optional<uint64_t> ab = checked_mul(a, b);
  return ab ? checked_mul(*ab, c) : std::nullopt;
}

// Model-to-world transforms: finite, affine (bottom row 0 0 0 1) and invertible, since the daemon
// transforms normals by the inverse transpose.
void check_transform(Checker& c, const Mat4f& t, const std::string& field) {
  for (size_t i = 0; i < 16; ++i) c.finite(t.m[i], field + "[" + std::to_string(i) + "]");
  if (!c.ok()) return;
  c.require(t.m[3] == 0.0f && t.m[7] == 0.0f && t.m[11] == 0.0f && t.m[15] == 1.0f, ErrorCode::InvalidField,
            field + " is not affine (its bottom row must be 0 0 0 1)");
  const auto e = [&](int row, int col) {
    return static_cast<double>(t.m[static_cast<size_t>(col) * 4 + static_cast<size_t>(row)]);
  };
  const double det = e(0, 0) * (e(1, 1) * e(2, 2) - e(2, 1) * e(1, 2)) -
                     e(0, 1) * (e(1, 0) * e(2, 2) - e(2, 0) * e(1, 2)) +
                     e(0, 2) * (e(1, 0) * e(2, 1) - e(2, 0) * e(1, 1));
  c.require(det != 0.0, ErrorCode::InvalidField, field + " is singular");
}

uint64_t raw_rgba8_size(uint64_t width, uint64_t height) { return width * height * 4; }  // each < 2^32: no wrap

// One image of upload_environment or an inline frame: sizes, then the bytes agree with the format.
void check_image(Checker& c, ImageFormat format, uint32_t width, uint32_t height, std::span<const uint8_t> data,
                 const Limits& limits, const std::string& field) {
  c.known(format, kImageFormatCount, field + ".format");
  c.in_range(width, 1, limits.max_image_dimension, field + ".width");
  c.in_range(height, 1, limits.max_image_dimension, field + ".height");
  if (!c.ok()) return;
  if (format == ImageFormat::RawRgba8) {
    c.require(data.size() == raw_rgba8_size(width, height), ErrorCode::InvalidField,
              field + ": " + std::to_string(data.size()) + " bytes of raw RGBA8, " + std::to_string(width) + "x" +
                  std::to_string(height) + " needs " + std::to_string(raw_rgba8_size(width, height)));
    return;
  }
  const std::optional<PngSize> png = read_png_size(data);
  c.require(png.has_value(), ErrorCode::InvalidField, field + " is not a PNG (signature and IHDR)");
  if (png)
    c.require(png->width == width && png->height == height, ErrorCode::InvalidField,
              field + ": the PNG is " + std::to_string(png->width) + "x" + std::to_string(png->height) +
                  ", the message says " + std::to_string(width) + "x" + std::to_string(height));
}

// An image of upload_environment: the 8-bit formats as check_image; an HDR file (version 2 layout
// only) by its signature, its size then checked by the daemon against the file's header before any
// pixel is decoded.
void check_environment_image(Checker& c, const EnvironmentImage& image, bool v2_layout, const Limits& limits,
                             const std::string& field) {
  c.known(image.format, kEnvironmentImageFormatCount, field + ".format");
  if (!c.ok()) return;
  if (image.format != ImageFormat::RadianceHdr && image.format != ImageFormat::OpenExr)
    return check_image(c, image.format, image.width, image.height, image.data, limits, field);
  c.require(v2_layout, ErrorCode::InvalidField,
            field + ".format " + std::string(image_format_name(image.format)) +
                " needs the version 2 layout (with exposure_stops)");
  c.in_range(image.width, 1, limits.max_image_dimension, field + ".width");
  c.in_range(image.height, 1, limits.max_image_dimension, field + ".height");
  if (!c.ok()) return;
  const std::span<const uint8_t> d = image.data;
  static constexpr std::string_view kRadiance = "#?RADIANCE", kRgbe = "#?RGBE";
  static constexpr std::array<uint8_t, 4> kExrMagic = {0x76, 0x2f, 0x31, 0x01};
  auto starts = [&d](auto sig) {
    return d.size() >= sig.size() && std::equal(sig.begin(), sig.end(), d.begin(),
                                                [](auto a, uint8_t b) { return static_cast<uint8_t>(a) == b; });
  };
  if (image.format == ImageFormat::RadianceHdr)
    c.require(starts(kRadiance) || starts(kRgbe), ErrorCode::InvalidField,
              field + " is not a Radiance HDR file (no #?RADIANCE or #?RGBE signature)");
  else
    c.require(starts(kExrMagic), ErrorCode::InvalidField,
              field + " is not an OpenEXR file (no magic number 76 2f 31 01)");
}

template <class E>
void check_unique(Checker& c, const std::vector<E>& values, uint32_t count, const std::string& field) {
  uint64_t seen = 0;  // every enum of a list has fewer than 64 values
  for (E v : values) {
    c.known(v, count, field);
    if (!c.ok()) return;
    const uint64_t bit = uint64_t{1} << static_cast<uint32_t>(v);
    c.require((seen & bit) == 0, ErrorCode::InvalidField, field + " lists a value twice");
    seen |= bit;
  }
}

template <class E>
bool contains(const std::vector<E>& values, E v) {
  return std::find(values.begin(), values.end(), v) != values.end();
}

void check(Checker& c, const Hello& m, const Limits& limits) {
  c.require(m.min_version >= 1 && m.min_version <= m.max_version, ErrorCode::InvalidField,
            "version range [" + std::to_string(m.min_version) + ", " + std::to_string(m.max_version) +
                "] is empty or starts below 1");
  c.text(m.client_name, limits, "client_name");
}

struct SceneObjectChecker {
  Checker& c;
  const Limits& limits;
  void operator()(const UvSphereParams& p) const {
    c.require(p.rings >= 2, ErrorCode::InvalidField, "uv_sphere.rings must be >= 2");
    c.require(p.segments >= 3, ErrorCode::InvalidField, "uv_sphere.segments must be >= 3");
    c.positive(p.radius, "uv_sphere.radius");
    if (c.ok()) c.triangles(mul3(2, p.segments, p.rings - 1), limits);
  }
  void operator()(const IcosphereParams& p) const {
    c.in_range(p.level, 0, 10, "icosphere.level");
    c.positive(p.radius, "icosphere.radius");
    if (c.ok()) c.triangles(uint64_t{20} << (2 * p.level), limits);
  }
  void operator()(const TorusParams& p) const {
    c.positive(p.minor_radius, "torus.minor_radius");
    c.finite(p.major_radius, "torus.major_radius");
    if (c.ok())
      c.require(p.major_radius > p.minor_radius, ErrorCode::InvalidField,
                "torus.major_radius must exceed minor_radius");
    c.require(p.major_segments >= 3, ErrorCode::InvalidField, "torus.major_segments must be >= 3");
    c.require(p.minor_segments >= 3, ErrorCode::InvalidField, "torus.minor_segments must be >= 3");
    if (c.ok()) c.triangles(mul3(2, p.major_segments, p.minor_segments), limits);
  }
  void operator()(const SmoothCubeParams& p) const {
    c.require(p.subdivisions >= 1, ErrorCode::InvalidField, "smooth_cube.subdivisions must be >= 1");
    c.positive(p.half_size, "smooth_cube.half_size");
    if (c.ok()) c.triangles(mul3(12, p.subdivisions, p.subdivisions), limits);
  }
  void operator()(const MeshId& id) const {
    c.require(!id.is_null(), ErrorCode::InvalidField, "mesh id generation 0 names no mesh");
  }
};

void check(Checker& c, const SelectScene& m, const Limits& limits) {
  std::visit(SceneObjectChecker{c, limits}, m.object);
  c.known(m.room, kRoomKindCount, "room");
  if (m.room == RoomKind::BuiltinRoom)
    c.positive(m.room_half_size, "room_half_size");
  else
    c.require(m.room_half_size == 0.0f, ErrorCode::InvalidField, "room_half_size must be 0 without a room");
  check_transform(c, m.object_transform, "object_transform");
}

void check(Checker& c, const UploadMesh& m, const Limits& limits) {
  c.at_most(m.positions.size(), limits.max_mesh_vertices, "vertex_count", "max_mesh_vertices");
  c.at_most(m.indices.size(), limits.max_mesh_indices, "index_count", "max_mesh_indices");
  c.require(m.normals.size() == m.positions.size(), ErrorCode::InvalidField, "normals and positions differ in count");
  c.require(m.positions.size() >= 3, ErrorCode::InvalidField, "a mesh needs at least 3 vertices");
  c.require(!m.indices.empty() && m.indices.size() % 3 == 0, ErrorCode::InvalidField,
            "index_count " + std::to_string(m.indices.size()) + " is not a positive multiple of 3");
  if (!c.ok()) return;
  for (size_t i = 0; i < m.positions.size() && c.ok(); ++i) {
    c.finite(m.positions[i], "positions[" + std::to_string(i) + "]");
    c.finite(m.normals[i], "normals[" + std::to_string(i) + "]");
    const Vec3f& n = m.normals[i];
    if (c.ok())
      c.require(n.x != 0.0f || n.y != 0.0f || n.z != 0.0f, ErrorCode::InvalidField,
                "normals[" + std::to_string(i) + "] is zero");
  }
  for (size_t i = 0; i < m.indices.size() && c.ok(); ++i)
    c.require(m.indices[i] < m.positions.size(), ErrorCode::InvalidField,
              "indices[" + std::to_string(i) + "] = " + std::to_string(m.indices[i]) + " is past the last vertex");
}

void check(Checker& c, const ReleaseMesh& m, const Limits&) {
  c.require(!m.mesh.is_null(), ErrorCode::InvalidField, "mesh id generation 0 names no mesh");
}

void check(Checker& c, const ReleaseFrame& m, const Limits&) {
  // Sequences count from 1 (the daemon's count of frames, this one included), so 0 names no frame.
  c.require(m.sequence != 0, ErrorCode::InvalidField, "sequence 0 names no frame");
}

void check(Checker& c, const KeepMesh& m, const Limits&) {
  c.require(!m.mesh.is_null(), ErrorCode::InvalidField, "mesh id generation 0 names no mesh");
}

void check(Checker& c, const GetAtlas& m, const Limits&) {
  c.known(m.format, kImageFormatCount, "format");
  c.known(m.delivery, kDeliveryCount, "delivery");
  // Which levels exist depends on the daemon's atlas (it answers limit_exceeded); none past 6 can.
  c.in_range(m.level, 0, kMaxAtlasLevel, "level");
}

void check(Checker& c, const Subscribe& m, const Limits&) {
  c.require(
      (m.events & ~kAllEvents) == 0, ErrorCode::InvalidField,
      "events " + std::to_string(m.events) + " has bits for no event kind (known: " + std::to_string(kAllEvents) + ")");
}

void check(Checker& c, const UploadEnvironment& m, const Limits& limits) {
  c.known(m.layout, kEnvironmentLayoutCount, "layout");
  if (!c.ok()) return;
  const size_t expected = m.layout == EnvironmentLayout::SixFaces ? 6 : 1;
  c.require(m.images.size() == expected, ErrorCode::InvalidField,
            std::to_string(m.images.size()) + " images, the layout needs " + std::to_string(expected));
  if (m.exposure_stops) {
    c.finite(*m.exposure_stops, "exposure_stops");
    if (c.ok() && !(*m.exposure_stops >= kMinExposureStops && *m.exposure_stops <= kMaxExposureStops)) {
      char text[64];
      std::snprintf(text, sizeof text, "exposure_stops %g is outside [%g, %g]", static_cast<double>(*m.exposure_stops),
                    static_cast<double>(kMinExposureStops), static_cast<double>(kMaxExposureStops));
      c.fail(ErrorCode::InvalidField, text);
    }
  }
  for (size_t i = 0; i < m.images.size() && c.ok(); ++i)
    check_environment_image(c, m.images[i], m.exposure_stops.has_value(), limits, "images[" + std::to_string(i) + "]");
  if (!c.ok()) return;
  const uint64_t w = m.images[0].width, h = m.images[0].height;
  switch (m.layout) {
    case EnvironmentLayout::SixFaces:
      for (const EnvironmentImage& image : m.images)
        c.require(image.width == w && image.height == w, ErrorCode::InvalidField,
                  "six faces must be square and of one size");
      break;
    case EnvironmentLayout::Grid3x2:
      c.require(w % 3 == 0 && w * 2 == h * 3, ErrorCode::InvalidField, "a 3x2 atlas is 3 faces wide and 2 high");
      break;
    case EnvironmentLayout::Strip6x1:
      c.require(w == h * 6, ErrorCode::InvalidField, "a 6x1 strip is 6 faces wide and 1 high");
      break;
    case EnvironmentLayout::HorizontalCross:
      c.require(w % 4 == 0 && w * 3 == h * 4, ErrorCode::InvalidField, "a cross is 4 faces wide and 3 high");
      break;
  }
}

// Version 3's refinement bound: finite, 0..kMaxDirectionErrorTexels, and 0 unless the flag says the
// request sets it (so that every bound has one encoding).
void check_direction_error(Checker& c, uint32_t flags, float bound) {
  c.finite(bound, "max_direction_error");
  if (!c.ok()) return;
  c.require(
      bound >= 0.0f && bound <= kMaxDirectionErrorTexels && !std::signbit(bound), ErrorCode::InvalidField,
      "max_direction_error must be in [0, " + std::to_string(static_cast<int>(kMaxDirectionErrorTexels)) + "] texels");
  c.require((flags & kQualityDirectionErrorSet) != 0 || bound == 0.0f, ErrorCode::InvalidField,
            "max_direction_error must be 0 unless flags has direction_error_set");
}

void check(Checker& c, const RenderQuality& q) {
  c.require((q.flags & ~kRenderQualityFlags) == 0, ErrorCode::InvalidField, "render flags: reserved bits set");
  check_direction_error(c, q.flags, q.max_direction_error);
  c.known(q.texture_filter, kTextureFilterCount, "texture_filter");
  c.in_range(q.reference_samples, 0, kMaxReferenceSamples, "reference_samples");
}

// Version 4's preset and projection; box_projection (every version's) may not contradict the
// projection, so that each request has one meaning.
void check(Checker& c, const RenderPresetQuality& q, bool box_projection) {
  c.known(q.preset, kQualityPresetCount, "quality_preset");
  c.known(q.projection, kProjectionCount, "projection");
  c.in_range(q.samples_per_axis, 0, kMaxSamplesPerAxis, "samples_per_axis");
  c.require(!(box_projection && q.projection == Projection::Infinite), ErrorCode::InvalidField,
            "box_projection set with projection infinite");
}

void check(Checker& c, const Render& m, const Limits& limits) {
  if (m.quality) check(c, *m.quality);
  if (m.preset_quality) check(c, *m.preset_quality, m.box_projection);
  c.known(m.mode, kRenderModeCount, "mode");
  c.known(m.format, kImageFormatCount, "format");
  c.known(m.delivery, kDeliveryCount, "delivery");
  c.finite(m.eye, "eye");
  c.finite(m.target, "target");
  c.finite(m.up, "up");
  c.finite(m.vertical_fov_deg, "vertical_fov_deg");
  if (!c.ok()) return;
  // In double, so that the cross product of float inputs is exact enough to be zero only when parallel.
  const auto d = [](const Vec3f& v) {
    return std::array<double, 3>{static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)};
  };
  const auto [ex, ey, ez] = d(m.eye);
  const auto [tx, ty, tz] = d(m.target);
  const auto [ux, uy, uz] = d(m.up);
  const double fx = tx - ex, fy = ty - ey, fz = tz - ez;
  c.require(fx != 0.0 || fy != 0.0 || fz != 0.0, ErrorCode::InvalidField, "target equals eye");
  const double cx = fy * uz - fz * uy, cy = fz * ux - fx * uz, cz = fx * uy - fy * ux;
  c.require(cx != 0.0 || cy != 0.0 || cz != 0.0, ErrorCode::InvalidField,
            "up is zero or parallel to the view direction");
  c.require(m.vertical_fov_deg > 0.0f && m.vertical_fov_deg < 180.0f, ErrorCode::InvalidField,
            "vertical_fov_deg must be in (0, 180)");
  c.in_range(m.width, 1, limits.max_image_dimension, "width");
  c.in_range(m.height, 1, limits.max_image_dimension, "height");
  // An inline raw frame of this size could never be sent back: say so now, not after rendering. The
  // pixels are a tail section, padded to 8 like any other.
  if (c.ok() && m.delivery == Delivery::Inline && m.format == ImageFormat::RawRgba8)
    c.at_most(kHeaderSize + kFrameFixedBodySize + detail::align8(raw_rgba8_size(m.width, m.height)),
              limits.max_frame_bytes, "inline raw frame size", "max_frame_bytes");
}

// `min_gutter`: a request must ask for at least one texel of gutter (with none, bilinear filtering at
// a face edge reads the neighbouring cell: a seam); a reply is read as it comes (an older daemon
// may have made one without gutters).
void check_uv_atlas(Checker& c, UvKind kind, AtlasLayout layout, uint32_t face_size, uint32_t gutter,
                    uint32_t min_gutter, const Limits& limits) {
  c.known(kind, kUvKindCount, "uv_kind");
  c.known(layout, kAtlasLayoutCount, "atlas_layout");
  c.in_range(face_size, 1, limits.max_image_dimension, "face_size");
  c.in_range(gutter, min_gutter, std::min<uint32_t>(kMaxAtlasGutter, face_size), "gutter");
}

void check(Checker& c, const GetUvs& m, const Limits& limits) {
  c.finite(m.eye, "eye");
  check_transform(c, m.object_transform, "object_transform");
  check_uv_atlas(c, m.uv_kind, m.atlas_layout, m.face_size, m.gutter, 1, limits);
  if (m.quality) {
    c.require((m.quality->flags & ~kUvQualityFlags) == 0, ErrorCode::InvalidField, "get_uvs flags: reserved bits set");
    check_direction_error(c, m.quality->flags, m.quality->max_direction_error);
  }
  if (m.preset_quality) {
    c.known(m.preset_quality->preset, kQualityPresetCount, "quality_preset");
    c.known(m.preset_quality->projection, kProjectionCount, "projection");
  }
}

void check(Checker&, const GetStats&, const Limits&) {}
void check(Checker&, const Ping&, const Limits&) {}
void check(Checker&, const Ack&, const Limits&) {}
// Version 3's extra counters: names SPEC.md §5.10 allows, none twice, none a named field's.
void check(Checker& c, const StatsReply& m, const Limits&) {
  if (!m.counter_list) {
    c.require(m.more.empty(), ErrorCode::InvalidField, "the version 1 and 2 stats have no place for more counters");
    return;
  }
  c.require(kStatsFields.size() + m.more.size() <= kMaxStatsCounters, ErrorCode::InvalidField,
            "more than " + std::to_string(kMaxStatsCounters) + " counters");
  std::vector<std::string_view> seen;
  for (const StatsCounter& counter : m.more) {
    const std::string& n = counter.name;
    const bool well_formed = !n.empty() && n.size() < kStatsNameBytes && n[0] >= 'a' && n[0] <= 'z' &&
                             std::all_of(n.begin(), n.end(), [](char ch) {
                               return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
                             });
    c.require(well_formed, ErrorCode::InvalidField,
              "counter name '" + n + "' is not 1 to 31 of [a-z0-9_] starting with a letter");
    const bool named =
        std::any_of(kStatsFields.begin(), kStatsFields.end(), [&](const StatsField& f) { return f.name == n; });
    c.require(!named && std::find(seen.begin(), seen.end(), n) == seen.end(), ErrorCode::InvalidField,
              "counter " + n + " appears twice");
    seen.push_back(n);
  }
}
void check(Checker&, const Pong&, const Limits&) {}
void check(Checker&, const GetResources&, const Limits&) {}
// Every value of every field is valid and no field constrains another (memory_used <= memory_peak is
// not checked): the figures are the daemon's own, and a client only shows them.
void check(Checker&, const ResourcesReply&, const Limits&) {}

void check(Checker& c, const HelloReply& m, const Limits& limits) {
  c.require(m.version >= kMinProtocolVersion && m.version <= kMaxProtocolVersion, ErrorCode::InvalidField,
            "version " + std::to_string(m.version) + " is not one this client speaks");
  const Capabilities& caps = m.capabilities;
  check_unique(c, caps.modes, kRenderModeCount, "modes");
  check_unique(c, caps.formats, kImageFormatCount, "formats");
  check_unique(c, caps.deliveries, kDeliveryCount, "deliveries");
  check_unique(c, caps.backends, kBackendCount, "backends");
  c.known(caps.active_backend, kBackendCount, "active_backend");
  c.require(contains(caps.deliveries, Delivery::Inline), ErrorCode::InvalidField, "deliveries must include inline");
  c.require(contains(caps.backends, caps.active_backend), ErrorCode::InvalidField, "active_backend is not in backends");
  if (std::optional<std::string> bad = m.limits.check()) c.fail(ErrorCode::InvalidField, "limits: " + *bad);
  c.text(m.server_description, limits, "server_description");
  if (m.version < 2) {  // the version 1 layout has no place for them
    c.require(caps.requested_backend == BackendRequest::Auto && caps.backend_fallback_reason.empty(),
              ErrorCode::InvalidField, "requested_backend and backend_fallback_reason exist only in version 2");
    return;
  }
  c.known(caps.requested_backend, kBackendRequestCount, "requested_backend");
  c.text(caps.backend_fallback_reason, limits, "backend_fallback_reason");
  // A named backend: it runs and there is no reason, or another one runs and the reason says why.
  const auto requested = static_cast<uint32_t>(caps.requested_backend);
  if (requested < kBackendCount) {
    const bool runs = static_cast<Backend>(requested) == caps.active_backend;
    c.require(runs == caps.backend_fallback_reason.empty(), ErrorCode::InvalidField,
              runs ? "backend_fallback_reason must be empty when the requested backend is active"
                   : "active_backend differs from requested_backend without a backend_fallback_reason");
  } else if (caps.requested_backend == BackendRequest::None) {
    c.require(caps.backend_fallback_reason.empty(), ErrorCode::InvalidField,
              "backend_fallback_reason with requested_backend none");
  }
}

void check(Checker& c, const MeshUploaded& m, const Limits&) {
  c.require(!m.mesh.is_null(), ErrorCode::InvalidField, "mesh id generation 0 names no mesh");
}

void check(Checker& c, const RenderedFrame& m, const Limits& limits) {
  c.known(m.mode, kRenderModeCount, "mode");
  c.known(m.delivery, kDeliveryCount, "delivery");
  if (m.delivery == Delivery::Inline) {
    c.require(m.memfd_size == 0, ErrorCode::InvalidField, "memfd_size must be 0 for inline delivery");
    check_image(c, m.format, m.width, m.height, m.inline_data, limits, "image");
    return;
  }
  c.require(m.inline_data.empty(), ErrorCode::InvalidField, "a memfd frame carries no inline bytes");
  c.in_range(m.width, 1, limits.max_image_dimension, "width");
  c.in_range(m.height, 1, limits.max_image_dimension, "height");
  c.at_most(m.memfd_size, limits.max_frame_bytes, "byte_length", "max_frame_bytes");
  if (m.format == ImageFormat::RawRgba8)
    c.require(m.memfd_size == raw_rgba8_size(m.width, m.height), ErrorCode::InvalidField,
              "byte_length disagrees with width x height x 4");
  else
    c.require(m.memfd_size > 0, ErrorCode::InvalidField, "an empty PNG");
}

void check(Checker& c, const UvBufferReply& m, const Limits& limits) {
  check_uv_atlas(c, m.uv_kind, m.atlas_layout, m.face_size, m.gutter, 0, limits);
  c.at_most(m.vertices.size(), limits.max_uv_vertices, "vertex_count", "max_uv_vertices");
  c.at_most(m.indices.size(), limits.max_uv_indices, "index_count", "max_uv_indices");
  c.require(m.indices.size() % 3 == 0, ErrorCode::InvalidField, "index_count is not a multiple of 3");
  if (!c.ok()) return;
  // Face ranges tile the index array in face order, so a client can draw face by face.
  uint64_t next_first = 0;
  for (size_t f = 0; f < 6; ++f) {
    const FaceRange& r = m.faces[f];
    const std::string field = "faces[" + std::to_string(f) + "]";
    c.require(r.first_index == next_first, ErrorCode::InvalidField,
              field + ".first_index is not where the last face ended");
    c.require(r.index_count % 3 == 0, ErrorCode::InvalidField, field + ".index_count is not a multiple of 3");
    next_first += r.index_count;
  }
  c.require(next_first == m.indices.size(), ErrorCode::InvalidField, "face ranges do not cover the indices");
  c.require(m.counters.triangles_out == m.indices.size() / 3, ErrorCode::InvalidField,
            "triangles_out disagrees with index_count");
  const bool affine = m.uv_kind != UvKind::Projective, projective = m.uv_kind != UvKind::Affine;
  for (size_t i = 0; i < m.vertices.size() && c.ok(); ++i) {
    const UvVertex& v = m.vertices[i];
    const std::string field = "vertices[" + std::to_string(i) + "]";
    c.finite(v.position, field + ".position");
    c.finite(v.normal, field + ".normal");
    c.finite(v.uv, field + ".uv");
    c.finite(v.uvq, field + ".uvq");
    c.require(v.face < 6, ErrorCode::InvalidField, field + ".face is not 0..5");
    // Coordinates not asked for are zero, so every buffer has one encoding.
    c.require(affine || v.uv == Vec2f{}, ErrorCode::InvalidField, field + ".uv must be 0 for projective UVs");
    c.require(projective || v.uvq == Vec3f{}, ErrorCode::InvalidField, field + ".uvq must be 0 for affine UVs");
  }
  for (size_t f = 0; f < 6 && c.ok(); ++f) {
    const FaceRange& r = m.faces[f];
    for (uint64_t i = r.first_index; i < uint64_t{r.first_index} + r.index_count && c.ok(); ++i) {
      const uint32_t index = m.indices[i];
      if (index >= m.vertices.size()) {
        c.fail(ErrorCode::InvalidField, "indices[" + std::to_string(i) + "] is past the last vertex");
      } else {
        c.require(m.vertices[index].face == f, ErrorCode::InvalidField,
                  "indices[" + std::to_string(i) + "] names a vertex of another face than its range's");
      }
    }
  }
}

void check(Checker& c, const AtlasReply& m, const Limits& limits) {
  c.known(m.atlas_layout, kAtlasLayoutCount, "atlas_layout");
  c.known(m.format, kImageFormatCount, "format");
  c.known(m.delivery, kDeliveryCount, "delivery");
  c.in_range(m.face_size, 1, limits.max_image_dimension, "face_size");
  if (!c.ok()) return;
  c.in_range(m.gutter, 1, std::min<uint64_t>(kMaxAtlasGutter, m.face_size), "gutter");
  if (!c.ok()) return;
  c.require(m.level < atlas_level_count(m.face_size, m.gutter), ErrorCode::InvalidField,
            "level " + std::to_string(m.level) + " is past the atlas's " +
                std::to_string(atlas_level_count(m.face_size, m.gutter)) +
                " levels (face size and gutter halve exactly, the gutter at least 1 texel)");
  if (!c.ok()) return;
  // The atlas is as wide as its layout makes it (up to 4 x (8192 + 128) texels): the image is checked
  // against that, not against max_image_dimension, which bounds face_size.
  const AtlasExtent e = m.extent();
  c.at_most(m.image_size(), limits.max_frame_bytes, "byte_length", "max_frame_bytes");
  if (m.delivery == Delivery::Inline) {
    c.require(m.memfd_size == 0, ErrorCode::InvalidField, "memfd_size must be 0 for inline delivery");
    c.require(m.sequence == 0, ErrorCode::InvalidField, "an inline atlas has sequence 0");
  } else {
    c.require(m.inline_data.empty(), ErrorCode::InvalidField, "a memfd atlas carries no inline bytes");
    c.require(m.sequence >= kAtlasSequenceBase, ErrorCode::InvalidField, "a memfd atlas's sequence is 2^63 or more");
  }
  if (!c.ok()) return;
  if (m.format == ImageFormat::RawRgba8) {
    c.require(m.image_size() == e.width * e.height * 4, ErrorCode::InvalidField,
              "byte_length disagrees with the atlas's width x height x 4");
    return;
  }
  c.require(m.image_size() > 0, ErrorCode::InvalidField, "an empty PNG");
  if (m.delivery != Delivery::Inline || !c.ok()) return;
  const std::optional<PngSize> png = read_png_size(m.inline_data);
  c.require(png.has_value(), ErrorCode::InvalidField, "image is not a PNG (signature and IHDR)");
  if (png)
    c.require(png->width == e.width && png->height == e.height, ErrorCode::InvalidField,
              "the PNG is " + std::to_string(png->width) + "x" + std::to_string(png->height) + ", the atlas " +
                  std::to_string(e.width) + "x" + std::to_string(e.height));
}

void check(Checker& c, const Event& m, const Limits&) {
  c.known(m.kind, kEventKindCount, "kind");
  if (!c.ok()) return;
  switch (m.kind) {
    case EventKind::EnvironmentChanged:
      c.require(m.faces != 0 && (m.faces & ~kAllFaces) == 0, ErrorCode::InvalidField,
                "faces must name 1 to 6 faces (bits 0..5)");
      break;
    case EventKind::SceneChanged:
      c.require(m.faces == 0, ErrorCode::InvalidField, "faces must be 0 for scene_changed");
      break;
    case EventKind::ShuttingDown:
      c.require(m.faces == 0 && m.generation == 0, ErrorCode::InvalidField,
                "faces and generation must be 0 for shutting_down");
      break;
  }
}

void check(Checker& c, const ErrorReply& m, const Limits& limits) {
  c.require(is_known_error_code(static_cast<uint32_t>(m.code)), ErrorCode::InvalidField, "code is unknown");
  c.text(m.message, limits, "message");
}

}  // namespace

template <MessageStruct T>
std::optional<MessageError> validate(const T& message, const Limits& limits) {
  Checker checker(message_type_name(message_type_of<T>()));
  check(checker, message, limits);
  return std::move(checker).result();
}

std::optional<MessageError> validate(const Message& message, const Limits& limits) {
  return std::visit([&](const auto& m) { return validate(m, limits); }, message);
}

#define ENVMAP_INSTANTIATE_VALIDATE(Enumerator, value, wire, T, since) \
  template std::optional<MessageError> validate<T>(const T&, const Limits&);
ENVMAP_PROTOCOL_MESSAGES(ENVMAP_INSTANTIATE_VALIDATE)
#undef ENVMAP_INSTANTIATE_VALIDATE

}  // namespace envmap::protocol
