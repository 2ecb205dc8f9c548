// CameraFaceFeeder: turns camera captures into environment faces, at the configured refresh rate,
// only for faces the current views sample.
//
// Mapping (documented contract, tested in camera_face_feeder_test):
// - fisheye-upper-hemisphere: the camera sits at the capture centre looking straight up (+Y), the
//   top edge of its image towards +Z and its right edge towards +X (seen from below, like any
//   upward camera, so the image is not mirrored). Lens model: equidistant (r = f * theta), the image
//   circle inscribed in the shorter image side spans fov_deg. It feeds the whole +Y face and the
//   upper halves (rows t < 0.5, where the direction has y > 0) of +X, -X, +Z and -Z. Texels beyond
//   the lens's field of view keep what they had.
// - single-face: the centre square of the image, scaled to the face, image row 0 at face row 0
//   (t = 0) and column 0 at s = 0, i.e. the face as cube_face.h and glTexImage2D see it.
//
// Used faces: the daemon passes the faces any current view samples, from the UV buffers it serves
// (used_faces() reads a buffer's per-face index counts). A tick with none of the configured faces in
// use captures nothing; a frame updates only fed faces that are in use, so the daemon re-uploads and
// refreshes gutters for exactly those.
#pragma once

#include <array>
#include <bitset>
#include <optional>
#include <vector>

#include <glm/vec2.hpp>

#include "geometry/image.h"
#include "geometry/uv_buffer.h"
#include "kiosk/camera_source.h"
#include "kiosk/config.h"
#include "kiosk/poll_set.h"

namespace envmap::kiosk {

using FaceMask = envmap::FaceMask;        // bit face_index(f) (geometry/cube_face.h)
using FaceImages = std::array<Image, 6>;  // indexed by face_index; the same type as gl::CubeFaces

// The faces a [camera] feeds: its faces list, or when empty every face its mode can feed.
FaceMask fed_faces(const CameraConfig& config);
// The faces a UV buffer draws from (a non-empty index range).
FaceMask used_faces(const UvBuffer& buffer);

// The rows of face f the mode writes, [begin, end) out of `size`.
struct RowRange {
  int begin = 0, end = 0;
};
RowRange fed_rows(CameraMode mode, CubeFace f, int size);

class CameraFaceFeeder {
 public:
  CameraFaceFeeder(CameraConfig config, CameraSource& source);

  // Starts the source and the refresh timer. The source's error (no camera) is returned as is.
  Status start();
  int fd() const { return poll_ ? poll_->fd() : -1; }
  // When fd() is readable: a refresh tick requests a capture if a fed face is in use; a finished
  // capture is mapped into `faces`. Returns the faces it changed.
  Result<FaceMask> dispatch(FaceImages& faces);

  void set_used_faces(FaceMask used) { used_ = used; }
  FaceMask wanted() const { return used_ & fed_; }

  // The parts of dispatch(), for tests and for a loop that owns its timers.
  Status on_refresh_tick();
  FaceMask on_frame(FaceImages& faces);
  // The mapping alone: writes `capture` into the wanted faces (each already sized, square).
  FaceMask map_capture(const Image& capture, FaceImages& faces);

  struct Stats {
    uint64_t ticks = 0, ticks_skipped_unused = 0, captures_requested = 0, frames = 0, face_updates = 0;
  };
  const Stats& stats() const { return stats_; }

 private:
  // Per face, where each texel samples the capture ((s, t) in [0,1]^2 of the capture; negative:
  // outside the lens). Rebuilt when the capture or face size changes.
  struct SampleMap {
    int capture_w = 0, capture_h = 0, face_size = 0;
    std::vector<glm::vec2> st;
  };
  const SampleMap& sample_map(CubeFace f, int capture_w, int capture_h, int face_size);

  CameraConfig config_;
  CameraSource& source_;
  FaceMask fed_;
  FaceMask used_;
  std::optional<PollSet> poll_;
  UniqueFd timer_;
  std::array<SampleMap, 6> maps_{};
  Stats stats_;
};

}  // namespace envmap::kiosk
