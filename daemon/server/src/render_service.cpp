#include "server/render_service.h"

#include <algorithm>
#include <string>

#include "common/log.h"
#include "geometry/raytracer.h"

namespace envmap::server {

Result<std::unique_ptr<RenderService>> RenderService::create(const RenderServiceOptions& options) {
  if (options.backend == "none") return std::unique_ptr<RenderService>(new RenderService(nullptr));
  gl::RendererOptions ro;
  ro.context.backend = options.backend;
  ro.context.fallback = options.backend_fallback;
  ro.atlas_gutter = options.atlas_gutter;
  ro.atlas_arrangement = options.atlas_arrangement;
  ro.atlas_face_size = options.atlas_face_size;
  ro.mipmaps = options.mipmaps;
  // The UV thread makes the frames' buffers with its pool; a frame that must make its own (its
  // buffer was for a mirror replaced meanwhile) does it here alone, without a second pool.
  ro.uv_threads = 1;
  ro.readback = options.readback;
  Result<std::unique_ptr<gl::Renderer>> r = gl::Renderer::create(ro);
  if (!r) return r.error();
  return std::unique_ptr<RenderService>(new RenderService(std::move(r.value())));
}

std::string RenderService::backend_name() const {
  return renderer_ ? std::string(renderer_->context().backend_name()) : "none";
}

gl::BackendSelection RenderService::backend_selection() const {
  return renderer_ ? renderer_->context().selection() : gl::BackendSelection{.requested = "none", .failed = {}};
}

std::string RenderService::describe() const {
  return renderer_ ? renderer_->context().describe() : "no GL (backend none)";
}

Status RenderService::sync(const SceneState& scene) {
  if (uploaded_environment_ != scene.environment_generation()) {
    const SceneState::EnvironmentChanges changes = scene.environment_changes_since(uploaded_environment_);
    if (changes.whole) {
      if (Status s = renderer_->set_environment({scene.faces(), scene.room()}); !s) return s;
    } else {
      // A camera refreshed some faces: their texels, and the gutters they feed, are all that moves.
      if (Status s = renderer_->update_environment_faces(scene.faces(), changes.faces); !s) return s;
      log_debug("environment: re-uploaded " + std::to_string(changes.faces.count()) + " of 6 faces (" +
                std::to_string(renderer_->environment_face_uploads()) + " face uploads in all)");
    }
    uploaded_environment_ = scene.environment_generation();
  }
  return sync_mirror(scene);
}

Status RenderService::sync_mirror(const SceneState& scene) {
  if (!renderer_ || uploaded_geometry_ == scene.geometry_generation()) return ok_status();
  if (Status s = renderer_->set_mirror(scene.mesh(), scene.transform(), scene.shared_mirror_clusters()); !s) return s;
  uploaded_geometry_ = scene.geometry_generation();
  return ok_status();
}

Status RenderService::prepare_gl(const SceneState& scene) {
  if (!renderer_) return Error{"this daemon runs without GL (backend none)"};
  // A room change moves the box too: the environment carries the room, so both re-upload.
  return sync(scene);
}

Status RenderService::render(const SceneState& scene, const Pose& pose, const gl::FrameOptions& frame, Image& out) {
  if (frame.mode == gl::RenderMode::Raytrace) {
    Result<ReferenceImage> ref = trace(scene, pose);
    if (!ref) return ref.error();
    out = std::move(ref->image);
    return ok_status();
  }
  if (Status s = prepare_gl(scene); !s) return s;
  return keep_timings(renderer_->render(pose, frame, out));
}

Status RenderService::render_into(const SceneState& scene, const Pose& pose, const gl::FrameOptions& frame,
                                  std::span<uint8_t> rgba) {
  if (frame.mode == gl::RenderMode::Raytrace) {
    Result<ReferenceImage> ref = trace(scene, pose);
    if (!ref) return ref.error();
    if (ref->image.rgba.size() != rgba.size())
      return Error{"render_into: the destination does not have the traced frame's size"};
    std::copy(ref->image.rgba.begin(), ref->image.rgba.end(), rgba.begin());
    return ok_status();
  }
  if (Status s = prepare_gl(scene); !s) return s;
  return keep_timings(renderer_->render_into(pose, frame, rgba));
}

Result<gl::Renderer::FrameTicket> RenderService::start_frame(const SceneState& scene, const Pose& pose,
                                                             const gl::FrameOptions& frame) {
  if (Status s = prepare_gl(scene); !s) return s.error();
  return renderer_->start_frame(pose, frame);
}

Status RenderService::finish_frame(gl::Renderer::FrameTicket ticket, std::span<uint8_t> rgba) {
  return keep_timings(renderer_->finish_frame(ticket, rgba));
}

Result<ReferenceImage> RenderService::trace(const SceneState& scene, const Pose& pose) {
  last_timings_ = {};  // the tracer has no GL timings
  return trace_reference(scene.scene(), pose);
}

Status RenderService::keep_timings(Status drawn) {
  if (drawn) last_timings_ = renderer_->last_timings();
  return drawn;
}

}  // namespace envmap::server
