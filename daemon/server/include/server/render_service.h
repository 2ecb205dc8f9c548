// The one GL context of the daemon: a Renderer kept in step with the SceneState (re-uploading the
// environment or the mirror only when their generation changed), plus the CPU ray tracer for the
// raytrace mode. Backend "none" runs without GL: UV buffers and raytrace still work, GL modes answer
// UnsupportedMode (for GL-less hosts and tests).
#pragma once

#include <memory>
#include <string>

#include "geometry/image.h"
#include "geometry/result.h"
#include "gl/renderer.h"
#include "server/scene_state.h"

namespace envmap::server {

struct RenderServiceOptions {
  std::string backend = "auto";  // gl/context.h names, "auto", or "none"
  int atlas_gutter = 2;
};

class RenderService {
 public:
  static Result<std::unique_ptr<RenderService>> create(const RenderServiceOptions& options);

  bool has_gl() const { return renderer_ != nullptr; }
  std::string backend_name() const;  // "none" without GL
  std::string describe() const;

  // Renders `mode` for `pose` into `out`. The scene must be loaded.
  Status render(const SceneState& scene, const Pose& pose, const gl::FrameOptions& frame, Image& out);
  // The UV buffer of the last atlas-mode frame (the UV cache takes a copy).
  const UvBuffer* last_uv_buffer() const { return renderer_ ? &renderer_->uv_buffer() : nullptr; }
  // Atlas-mode renders that reused the previous frame's UV buffer (same eye, mirror and options).
  uint64_t uv_reuses() const { return renderer_ ? renderer_->uv_reuses() : 0; }
  uint64_t uv_generations() const { return renderer_ ? renderer_->uv_generations() : 0; }

 private:
  explicit RenderService(std::unique_ptr<gl::Renderer> renderer) : renderer_(std::move(renderer)) {}
  Status sync(const SceneState& scene);
  std::unique_ptr<gl::Renderer> renderer_;
  uint64_t uploaded_geometry_ = ~uint64_t{0};
  uint64_t uploaded_environment_ = ~uint64_t{0};
};

}  // namespace envmap::server
