// The one GL context of the daemon: a Renderer kept in step with the SceneState (re-uploading the
// environment or the mirror only when their generation changed, and of the environment only the
// faces changed since the last upload when nothing else did), plus the CPU ray tracer for the
// raytrace mode. Backend "none" runs without GL: UV buffers and raytrace still work, GL modes answer
// UnsupportedMode (for GL-less hosts and tests).
//
// It also keeps the memfds that raw memfd frames are read back into (MemfdPool): a frame goes
// take_frame_memfd -> render_into its mapping -> WritableMemfd::seal -> send, so its pixels are
// written once, by glReadPixels, into the memory the client maps.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "common/result.h"
#include "geometry/image.h"
#include "geometry/raytracer.h"
#include "gl/quality_preset.h"
#include "gl/renderer.h"
#include "server/memfd.h"
#include "server/scene_state.h"

namespace envmap::server {

struct RenderServiceOptions {
  std::string backend = "auto";   // gl/context.h names, "auto", or "none"
  bool backend_fallback = false;  // a named backend that fails gives way to the rest of the auto order
  int atlas_gutter = 2;
  AtlasArrangement atlas_arrangement = AtlasArrangement::Grid3x2;
  int atlas_face_size = 0;  // 0: the environment faces' own size (gl::RendererOptions)
  // The daemon's quality settings (--quality, --mipmaps, --max-direction-error; [atlas] quality,
  // mipmaps, max_direction_error): what requests get that leave them to it (render_quality.h).
  gl::QualityPreset quality = gl::kDefaultQualityPreset;
  bool mipmaps = false;  // the mip chains are built; presets that sample them trilinear do so
  // Set: replaces the daemon's preset's refinement bound, texels of the atlas face (0 = off).
  std::optional<float> max_direction_error;
  // --readback (gl/renderer.h): auto takes pixel-buffer readback on a GPU, direct on llvmpipe.
  gl::ReadbackMode readback = gl::ReadbackMode::Auto;
};

class RenderService {
 public:
  static Result<std::unique_ptr<RenderService>> create(const RenderServiceOptions& options);

  bool has_gl() const { return renderer_ != nullptr; }
  std::string backend_name() const;  // "none" without GL
  std::string describe() const;
  // What the configuration asked for and what failed first (gl/context.h); "none": no GL was asked for.
  gl::BackendSelection backend_selection() const;

  // The scene's mirror into the renderer now, when it changed (a render does it too): the renderer
  // then holds nothing of the old mirror (its copy of the mesh, its clusters, what its frames grew),
  // so that a large mesh's memory goes when the scene leaves it, not at the next render.
  Status sync_mirror(const SceneState& scene);
  // Renders `mode` for `pose` into `out`. The scene must be loaded.
  Status render(const SceneState& scene, const Pose& pose, const gl::FrameOptions& frame, Image& out);
  // The same into `rgba`, exactly pose.width * pose.height * 4 bytes (row 0 top): a GL mode reads
  // back straight into it; raytrace copies its image in.
  Status render_into(const SceneState& scene, const Pose& pose, const gl::FrameOptions& frame, std::span<uint8_t> rgba);
  // Where the last successful render spent its time (gl/renderer.h); all zero after a raytrace,
  // whose time is all tracing.
  const gl::FrameTimings& last_timings() const { return last_timings_; }

  // Deferred readback (gl::Renderer::start_frame; pixel-buffer readback resolved for this context):
  // a GL frame is drawn and its readback started, then finished later into its destination.
  bool deferred_readback() const { return renderer_ && renderer_->deferred_readback(); }
  Result<gl::Renderer::FrameTicket> start_frame(const SceneState& scene, const Pose& pose,
                                                const gl::FrameOptions& frame);
  // Keeps the finished frame's timings (last_timings) when it succeeds.
  Status finish_frame(gl::Renderer::FrameTicket ticket, std::span<uint8_t> rgba);
  uint64_t readback_bytes() const { return renderer_ ? renderer_->readback_bytes() : 0; }
  uint64_t target_bytes() const { return renderer_ ? renderer_->target_bytes() : 0; }
  uint64_t supersampled_target_bytes() const { return renderer_ ? renderer_->supersampled_target_bytes() : 0; }
  void release_supersampled_target() {
    if (renderer_) renderer_->release_supersampled_target();
  }

  // A writable memfd of `size` bytes to render a memfd frame into, usually prepared ahead of time.
  Result<WritableMemfd> take_frame_memfd(size_t size) { return frame_memfds_.take(size); }
  MemfdPool::Stats frame_memfd_stats() const { return frame_memfds_.stats(); }
  // The UV buffer of the last atlas-mode frame (which faces the view sampled, for the camera).
  const UvBuffer* last_uv_buffer() const { return renderer_ ? &renderer_->uv_buffer() : nullptr; }
  // Buffers the renderer made itself, on this thread: frames that brought none that fitted (the UV
  // thread makes the rest), and the memory that keeps.
  uint64_t uv_generations() const { return renderer_ ? renderer_->uv_generations() : 0; }
  uint64_t own_uv_bytes() const { return renderer_ ? renderer_->own_uv_bytes() : 0; }
  // Environment uploads (gl/renderer.h): whole ones, and faces re-uploaded in all.
  uint64_t environment_full_uploads() const { return renderer_ ? renderer_->environment_full_uploads() : 0; }
  uint64_t environment_face_uploads() const { return renderer_ ? renderer_->environment_face_uploads() : 0; }

 private:
  explicit RenderService(std::unique_ptr<gl::Renderer> renderer) : renderer_(std::move(renderer)) {}
  Status sync(const SceneState& scene);
  // The checks and scene upload before a GL frame, shared by render and render_into.
  Status prepare_gl(const SceneState& scene);
  // The CPU reference of the pose (raytrace mode), which leaves last_timings() empty.
  Result<ReferenceImage> trace(const SceneState& scene, const Pose& pose);
  // `drawn`, the outcome of a GL draw, after keeping its timings when it succeeded.
  Status keep_timings(Status drawn);
  std::unique_ptr<gl::Renderer> renderer_;
  gl::FrameTimings last_timings_;
  MemfdPool frame_memfds_;
  uint64_t uploaded_geometry_ = ~uint64_t{0};
  uint64_t uploaded_environment_ = ~uint64_t{0};
};

}  // namespace envmap::server
