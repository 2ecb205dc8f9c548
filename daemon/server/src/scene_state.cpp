#include "server/scene_state.h"

#include <algorithm>
#include <string>

#include "geometry/mesh_builtin.h"
#include "gl/renderer.h"
#include "io/cube_layout.h"
#include "io/hdr_image.h"
#include "io/image_file.h"
#include "server/wire_convert.h"

namespace envmap::server {

namespace {

using protocol::ErrorCode;
using protocol::MessageError;

// Without a room the environment is "at infinity": a box this large around the capture centre
// stands in for it, so the background and clip planes still have a box (box projection is refused).
constexpr float kRoomlessHalfSize = 1000.0f;

}  // namespace

uint64_t builtin_triangles(const protocol::SceneObject& object) {
  struct Count {
    uint64_t operator()(const protocol::UvSphereParams& p) const {
      return 2ull * p.segments * (p.rings > 0 ? p.rings - 1 : 0);
    }
    uint64_t operator()(const protocol::IcosphereParams& p) const {
      return p.level > 12 ? UINT64_MAX : 20ull << (2 * p.level);
    }
    uint64_t operator()(const protocol::TorusParams& p) const { return 2ull * p.major_segments * p.minor_segments; }
    uint64_t operator()(const protocol::SmoothCubeParams& p) const {
      return p.subdivisions > (1u << 20) ? UINT64_MAX : 12ull * p.subdivisions * p.subdivisions;
    }
    uint64_t operator()(const protocol::MeshId&) const { return 0; }
  };
  return std::visit(Count{}, object);
}

namespace {

Result<Mesh> build_object(const protocol::SceneObject& object, const Mesh* uploaded) {
  struct Build {
    const Mesh* uploaded;
    Result<Mesh> operator()(const protocol::UvSphereParams& p) const {
      return make_uv_sphere(
          {.rings = static_cast<int>(p.rings), .segments = static_cast<int>(p.segments), .radius = p.radius});
    }
    Result<Mesh> operator()(const protocol::IcosphereParams& p) const {
      return make_icosphere({.level = static_cast<int>(p.level), .radius = p.radius});
    }
    Result<Mesh> operator()(const protocol::TorusParams& p) const {
      return make_torus({.major_radius = p.major_radius,
                         .minor_radius = p.minor_radius,
                         .major_segments = static_cast<int>(p.major_segments),
                         .minor_segments = static_cast<int>(p.minor_segments)});
    }
    Result<Mesh> operator()(const protocol::SmoothCubeParams& p) const {
      return make_smooth_cube({.subdivisions = static_cast<int>(p.subdivisions), .half_size = p.half_size});
    }
    Result<Mesh> operator()(const protocol::MeshId&) const {
      if (!uploaded) return Error{"mesh id does not name a live mesh"};
      return *uploaded;
    }
  };
  return std::visit(Build{uploaded}, object);
}

}  // namespace

void SceneState::set_mirror(Mesh mesh, const ObjectTransform& transform) {
  mesh_ = std::make_shared<const Mesh>(std::move(mesh));
  topology_ = analyse_topology(*mesh_);
  Result<MeshClusters> clusters = MeshClusters::build(*mesh_);
  clusters_.reset();
  if (clusters) clusters_ = std::make_shared<const MeshClusters>(std::move(clusters).value());
  transform_ = transform;
  scene_.mirror = MirrorMesh{*mesh_, transform_};
  ++geometry_generation_;
}

void SceneState::environment_replaced() {
  ++environment_generation_;
  whole_environment_generation_ = environment_generation_;
  face_generations_.fill(environment_generation_);
}

Status SceneState::load_default() {
  Scene scene = make_default_scene(config_.face_size);
  Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, config_.sphere_triangles);
  if (!mirror) return mirror.error();
  faces_ = render_cube_faces(scene, config_.face_size);
  scene_ = std::move(scene);
  has_room_ = true;
  environment_in_room_ = true;
  set_mirror(std::move(mirror->mesh), mirror->transform);
  environment_replaced();
  return ok_status();
}

std::optional<MessageError> SceneState::select(const protocol::SelectScene& request, const Mesh* uploaded,
                                               const protocol::Limits& limits) {
  if (std::holds_alternative<protocol::MeshId>(request.object) && !uploaded)
    return MessageError{ErrorCode::UnknownMeshId, "select_scene.object: mesh id names no live mesh"};
  if (builtin_triangles(request.object) > limits.max_scene_triangles)
    return MessageError{ErrorCode::LimitExceeded, "select_scene.object: more than max_scene_triangles = " +
                                                      std::to_string(limits.max_scene_triangles)};
  Result<ObjectTransform> transform = ObjectTransform::from_model(to_glm(request.object_transform));
  if (!transform)
    return MessageError{ErrorCode::InvalidField, "select_scene.object_transform: " + transform.error().message};
  Result<Mesh> mesh = build_object(request.object, uploaded);
  if (!mesh) return MessageError{ErrorCode::InvalidField, "select_scene.object: " + mesh.error().message};

  Room room;
  const bool builtin = request.room == protocol::RoomKind::BuiltinRoom;
  const float h = builtin ? request.room_half_size : kRoomlessHalfSize;
  if (!(h > 0.0f) || h > 1.0e6f)
    return MessageError{ErrorCode::InvalidField, "select_scene.room_half_size must be in (0, 1e6]"};
  room.min = glm::vec3(-h);
  room.max = glm::vec3(h);
  if (Status s = validate_room(room); !s)
    return MessageError{ErrorCode::InvalidField, "select_scene.room: " + s.error().message};

  Scene candidate;
  candidate.room = room;
  candidate.mirror = MirrorMesh{mesh.value(), transform.value()};
  if (builtin) {
    candidate.walls = make_wall_textures(config_.face_size);
  } else {
    candidate.walls = faces_;  // the uploaded (or current) environment, seen from the centre
  }
  if (Status s = validate_scene(candidate); !s)
    return MessageError{ErrorCode::InvalidField, "select_scene: " + s.error().message};

  if (builtin) faces_ = render_cube_faces(candidate, config_.face_size);
  environment_replaced();  // the renderer's environment carries the room, which changed
  scene_ = std::move(candidate);
  has_room_ = builtin;
  environment_in_room_ = builtin;
  set_mirror(std::move(mesh.value()), transform.value());
  return std::nullopt;
}

namespace {

// One range for the exposure everywhere: the wire (SPEC.md §5.5), --env-exposure and the config key.
static_assert(io::kMinExposureStops == protocol::kMinExposureStops &&
              io::kMaxExposureStops == protocol::kMaxExposureStops);

// One uploaded image, decoded (PNG), decoded and tone-mapped (HDR), or taken as it is (raw RGBA8,
// its size already checked).
std::optional<MessageError> image_of(const protocol::EnvironmentImage& in, const std::string& what,
                                     float exposure_stops, Image& out) {
  if (in.format == protocol::ImageFormat::RadianceHdr || in.format == protocol::ImageFormat::OpenExr) {
    io::DecodeOptions options;
    options.tone.exposure_stops = exposure_stops;
    options.expected = io::ImageSize{static_cast<int>(in.width), static_cast<int>(in.height)};
    options.require =
        in.format == protocol::ImageFormat::RadianceHdr ? io::ImageFormat::RadianceHdr : io::ImageFormat::OpenExr;
    Result<Image> decoded = io::decode_image(in.data.data(), in.data.size(), what, options);
    if (!decoded) return MessageError{ErrorCode::ImageDecodeFailed, decoded.error().message};
    out = std::move(decoded.value());
    return std::nullopt;
  }
  if (in.format == protocol::ImageFormat::Png) {
    Result<Image> decoded = decode_png(in.data.data(), in.data.size());
    if (!decoded) return MessageError{ErrorCode::ImageDecodeFailed, what + ": " + decoded.error().message};
    out = std::move(decoded.value());
    return std::nullopt;
  }
  // 64-bit: the decoder has checked this already, but the product is cheap to recheck here.
  const uint64_t expected = uint64_t{in.width} * in.height * 4;
  if (in.data.size() != expected) return MessageError{ErrorCode::InvalidField, what + ": raw image size mismatch"};
  out = Image(static_cast<int>(in.width), static_cast<int>(in.height));
  out.rgba = in.data;
  return std::nullopt;
}

// SPEC.md §5.5: the one-image layouts place the faces as the atlas layouts do, without gutters, all
// in GL orientation; io's layouts of the same names are exactly these.
io::CubeLayout cube_layout_of(protocol::EnvironmentLayout layout) {
  switch (layout) {
    case protocol::EnvironmentLayout::Grid3x2: return io::CubeLayout::Grid3x2;
    case protocol::EnvironmentLayout::Strip6x1: return io::CubeLayout::Strip6x1;
    case protocol::EnvironmentLayout::HorizontalCross: return io::CubeLayout::HorizontalCross;
    case protocol::EnvironmentLayout::SixFaces: break;
  }
  return io::CubeLayout::Auto;
}

}  // namespace

uint64_t decoded_environment_bytes(const protocol::UploadEnvironment& request) {
  uint64_t decoded = 0, hdr_work = 0;
  for (const protocol::EnvironmentImage& image : request.images) {
    const uint64_t texels = uint64_t{image.width} * image.height;
    decoded += texels * 4;
    // One HDR image is decoded at a time; its float pixels live until it is tone-mapped.
    if (image.format == protocol::ImageFormat::RadianceHdr || image.format == protocol::ImageFormat::OpenExr)
      hdr_work = std::max(hdr_work, io::hdr_decode_peak_bytes(image.width, image.height) - texels * 4);
  }
  return 2 * decoded + hdr_work;  // the decoded images, then the faces split out of them (or copied)
}

std::optional<MessageError> decode_environment(const protocol::UploadEnvironment& request, gl::CubeFaces& faces,
                                               float base_exposure_stops) {
  const float exposure = base_exposure_stops + request.exposure_stops.value_or(0.0f);
  if (request.layout == protocol::EnvironmentLayout::SixFaces) {
    if (request.images.size() != 6)
      return MessageError{ErrorCode::InvalidField, "upload_environment: six faces expected"};
    for (size_t i = 0; i < 6; ++i)
      if (auto err =
              image_of(request.images[i], "upload_environment.images[" + std::to_string(i) + "]", exposure, faces[i]))
        return err;
  } else {
    if (request.images.size() != 1)
      return MessageError{ErrorCode::InvalidField, "upload_environment: one image expected"};
    Image whole;
    if (auto err = image_of(request.images[0], "upload_environment.images[0]", exposure, whole)) return err;
    Result<io::FaceImages> split = io::faces_from_layout(whole, cube_layout_of(request.layout));
    if (!split) return MessageError{ErrorCode::InvalidField, "upload_environment: " + split.error().message};
    faces = std::move(split.value());
  }
  if (Status s = gl::validate_cube_faces(faces); !s)
    return MessageError{ErrorCode::InvalidField, "upload_environment: " + s.error().message};
  return std::nullopt;
}

std::optional<MessageError> SceneState::set_environment(gl::CubeFaces faces) {
  if (Status s = gl::validate_cube_faces(faces); !s)
    return MessageError{ErrorCode::InvalidField, "upload_environment: " + s.error().message};
  // The walls of the reference become the faces: exact for a cube room centred on the capture centre.
  faces_ = std::move(faces);
  scene_.walls = faces_;
  environment_in_room_ = false;  // captured wherever the uploader was: at infinity
  environment_replaced();
  return std::nullopt;
}

Status SceneState::update_faces(const gl::CubeFaces& faces, FaceMask changed) {
  for (CubeFace f : kAllCubeFaces) {
    const size_t i = static_cast<size_t>(face_index(f));
    if (!changed.test(i)) continue;
    const Image& face = faces[i];
    const int n = faces_[i].width;
    if (!face.is(n, n))
      return Error{"face " + std::string(face_name(f)) + " is " + std::to_string(face.width) + "x" +
                   std::to_string(face.height) + ", the environment's faces are " + std::to_string(n) + "x" +
                   std::to_string(n)};
  }
  if (changed.none()) return ok_status();
  environment_in_room_ = false;  // a camera's faces: at infinity
  ++environment_generation_;
  for (size_t i = 0; i < faces.size(); ++i) {
    if (!changed.test(i)) continue;
    faces_[i] = faces[i];
    scene_.walls[i] = faces_[i];
    face_generations_[i] = environment_generation_;
  }
  return ok_status();
}

SceneState::EnvironmentChanges SceneState::environment_changes_since(uint64_t generation) const {
  // Generations only grow: one from the future is not ours, one before a whole change saw none of it.
  if (generation > environment_generation_ || generation < whole_environment_generation_) return {};
  EnvironmentChanges changes{.whole = false, .faces = {}};
  for (size_t i = 0; i < face_generations_.size(); ++i)
    if (face_generations_[i] > generation) changes.faces.set(i);
  // Every face new since: a partial upload would cost what a whole one does, and the whole one also
  // renews what is not per face.
  if (changes.faces.all()) return {};
  return changes;
}

}  // namespace envmap::server
