#include "kiosk/camera_face_feeder.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace envmap::kiosk {

namespace {
constexpr uint32_t kTimerTag = 0;
constexpr uint32_t kFrameTag = 1;
constexpr double kPi = 3.14159265358979323846;
}  // namespace

FaceMask fed_faces(const CameraConfig& config) {
  FaceMask mask;
  if (!config.faces.empty()) {
    for (CubeFace f : config.faces) mask.set(static_cast<size_t>(face_index(f)));
    if (config.mode == CameraMode::FisheyeUpperHemisphere) mask.reset(static_cast<size_t>(face_index(CubeFace::NegY)));
    return mask;
  }
  if (config.mode == CameraMode::FisheyeUpperHemisphere) {
    for (CubeFace f : kAllCubeFaces)
      if (f != CubeFace::NegY) mask.set(static_cast<size_t>(face_index(f)));
  }
  return mask;  // single-face without a face: validation rejects it, so this is empty
}

FaceMask used_faces(const UvBuffer& buffer) {
  FaceMask mask;
  for (size_t i = 0; i < 6; ++i)
    if (buffer.faces[i].index_count > 0) mask.set(i);
  return mask;
}

RowRange fed_rows(CameraMode mode, CubeFace f, int size) {
  if (mode == CameraMode::SingleFace || f == CubeFace::PosY) return {0, size};
  // Side faces: t = (-ry/|ma| + 1)/2, so y > 0 is t < 0.5, the first size/2 rows.
  return {0, size / 2};
}

CameraFaceFeeder::CameraFaceFeeder(CameraConfig config, CameraSource& source)
    : config_(std::move(config)), source_(source), fed_(fed_faces(config_)) {}

Status CameraFaceFeeder::start() {
  if (Status st = source_.start(); !st) return st;
  Result<PollSet> poll = PollSet::create();
  if (!poll) return poll.error();
  poll_.emplace(std::move(poll.value()));
  const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / config_.refresh_hz));
  Result<UniqueFd> timer = make_periodic_timer(period);
  if (!timer) return timer.error();
  timer_ = std::move(timer.value());
  if (Status st = poll_->add(timer_.get(), kTimerTag); !st) return st;
  return poll_->add(source_.fd(), kFrameTag);
}

Result<FaceMask> CameraFaceFeeder::dispatch(FaceImages& faces) {
  if (!poll_) return Error{"camera: dispatch() before start()"};
  Result<uint32_t> ready = poll_->ready_mask();
  if (!ready) return ready.error();
  FaceMask changed;
  if ((ready.value() & (1u << kTimerTag)) && drain_timer(timer_.get()) > 0) {
    if (Status st = on_refresh_tick(); !st) return st.error();
  }
  if (ready.value() & (1u << kFrameTag)) changed = on_frame(faces);
  return changed;
}

Status CameraFaceFeeder::on_refresh_tick() {
  ++stats_.ticks;
  if (wanted().none()) {
    ++stats_.ticks_skipped_unused;  // nothing visible comes from the camera: leave it idle
    return ok_status();
  }
  ++stats_.captures_requested;
  return source_.request_capture();
}

FaceMask CameraFaceFeeder::on_frame(FaceImages& faces) {
  std::optional<Image> frame = source_.take_frame();
  if (!frame || frame->empty()) return {};
  ++stats_.frames;
  return map_capture(*frame, faces);
}

const CameraFaceFeeder::SampleMap& CameraFaceFeeder::sample_map(CubeFace f, int cw, int ch, int n) {
  SampleMap& m = maps_[static_cast<size_t>(face_index(f))];
  if (m.capture_w == cw && m.capture_h == ch && m.face_size == n) return m;
  m = {cw, ch, n, std::vector<glm::vec2>(static_cast<size_t>(n) * static_cast<size_t>(n), glm::vec2(-1.0f))};
  const RowRange rows = fed_rows(config_.mode, f, n);
  if (config_.mode == CameraMode::SingleFace) {
    // The centre square of the capture, in capture (s, t).
    const double side = std::min(cw, ch);
    const double s0 = (cw - side) / 2.0 / cw, t0 = (ch - side) / 2.0 / ch;
    for (int j = rows.begin; j < rows.end; ++j)
      for (int i = 0; i < n; ++i)
        m.st[static_cast<size_t>(j) * static_cast<size_t>(n) + static_cast<size_t>(i)] = glm::vec2(
            static_cast<float>(s0 + (i + 0.5) / n * side / cw), static_cast<float>(t0 + (j + 0.5) / n * side / ch));
    return m;
  }
  // Fisheye looking up: camera axes x = +X (image right), y = -Z (image down), z = +Y (optical axis).
  const double radius = std::min(cw, ch) / 2.0;
  const double half_fov = config_.fov_deg / 2.0 * kPi / 180.0;
  for (int j = rows.begin; j < rows.end; ++j) {
    for (int i = 0; i < n; ++i) {
      const glm::dvec3 d = glm::normalize(face_direction(f, glm::dvec2((i + 0.5) / n, (j + 0.5) / n)));
      const double theta = std::acos(std::clamp(d.y, -1.0, 1.0));
      if (theta > half_fov) continue;
      const double r = radius * theta / half_fov;
      const double phi = std::atan2(-d.z, d.x);
      const double px = cw / 2.0 + r * std::cos(phi), py = ch / 2.0 + r * std::sin(phi);
      m.st[static_cast<size_t>(j) * static_cast<size_t>(n) + static_cast<size_t>(i)] =
          glm::vec2(static_cast<float>(px / cw), static_cast<float>(py / ch));
    }
  }
  return m;
}

FaceMask CameraFaceFeeder::map_capture(const Image& capture, FaceImages& faces) {
  FaceMask changed;
  for (CubeFace f : kAllCubeFaces) {
    const size_t fi = static_cast<size_t>(face_index(f));
    Image& face = faces[fi];
    if (!wanted().test(fi) || face.empty() || face.width != face.height) continue;
    const SampleMap& m = sample_map(f, capture.width, capture.height, face.width);
    const RowRange rows = fed_rows(config_.mode, f, face.width);
    for (int j = rows.begin; j < rows.end; ++j) {
      for (int i = 0; i < face.width; ++i) {
        const glm::vec2 st = m.st[static_cast<size_t>(j) * static_cast<size_t>(face.width) + static_cast<size_t>(i)];
        if (st.x < 0.0f) continue;  // beyond the lens: keep the old texel
        put_pixel(face, i, j, sample_bilinear(capture, st.x, st.y));
      }
    }
    changed.set(fi);
    ++stats_.face_updates;
  }
  return changed;
}

}  // namespace envmap::kiosk
