// Start-up's restore of the saved state (server.h, state_store.h): each part goes through the checks
// a client's request would, in the order that gives the picture that was shown (state_recording.h).
// A part that fails is logged with its reason and left out; the rest is restored.
#include <chrono>
#include <string>

#include "common/log.h"
#include "server/server.h"
#include "server/state_recording.h"
#include "server/work_estimates.h"

namespace envmap::server {

namespace {

// Milliseconds since `since`, one decimal, for the log.
std::string ms_since(std::chrono::steady_clock::time_point since) {
  const auto us =
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - since).count();
  return std::to_string(us / 1000) + "." + std::to_string(us % 1000 / 100) + " ms";
}

}  // namespace

void Server::restore_state() {
  const auto started = std::chrono::steady_clock::now();
  StateStore::Options options;
  options.directory = config_.state_directory;
  state_ = std::make_unique<StateStore>(std::move(options), budget_);
  requests_->save_state_in(state_.get());
  kiosk_->save_state_in(state_.get());
  std::optional<StateRecord> saved = state_->load();
  StateRecord shown;  // what was restored: the writer's first record
  if (saved) {
    shown.kept_meshes = requests_->restore_kept_meshes(saved->kept_meshes);
    std::string parts;  // how long each part took
    const auto scene_started = std::chrono::steady_clock::now();
    if (saved->scene) {
      Result<protocol::SelectScene> scene = saved_scene(*saved->scene, config_.limits);
      std::optional<protocol::MessageError> err;
      if (!scene) {
        err = protocol::MessageError{protocol::ErrorCode::InvalidField, scene.error().message};
      } else if (std::holds_alternative<protocol::MeshId>(scene->object) && !saved->scene_mesh) {
        err = protocol::MessageError{protocol::ErrorCode::InvalidField, "its mesh is missing"};
      } else if (Status v = saved->scene_mesh ? validate_mesh(*saved->scene_mesh) : ok_status(); !v) {
        err = protocol::MessageError{protocol::ErrorCode::InvalidField, v.error().message};
      } else {
        work_->gl_thread().run_and_wait([&] { err = work_->gl().select(*scene, saved->scene_mesh); });
      }
      if (err) {
        log_warning("state: the saved scene was not restored: " + err->detail);
      } else {
        shown.scene = saved->scene;
        // The scene's own copy, which its reservation pays for; the file's copy goes with `saved`.
        if (saved->scene_mesh) shown.scene_mesh = work_->gl().mirror_snapshot()->mesh;
      }
      parts += "; scene " + ms_since(scene_started);
    }
    const auto environment_started = std::chrono::steady_clock::now();
    if (saved->environment) {
      Result<protocol::UploadEnvironment> env = saved_environment(*saved->environment, config_.limits);
      std::optional<protocol::MessageError> err;
      gl::CubeFaces faces;
      if (!env) {
        err = protocol::MessageError{protocol::ErrorCode::InvalidField, env.error().message};
      } else {
        // Decoded as an upload is: its peak reserved first (uploads.cpp).
        const uint64_t face = env->images.empty() ? 0 : env->images[0].width;
        const uint64_t wanted = decoded_environment_bytes(*env) + scene_bytes(0, face);
        Reservation work = budget_.try_reserve(MemoryUse::Work, wanted);
        if (work.empty())
          err =
              protocol::MessageError{protocol::ErrorCode::OverBudget, budget_.refusal("the saved environment", wanted)};
        else
          err = decode_environment(*env, faces, config_.scene.environment_exposure_stops);
        if (!err) work_->gl_thread().run_and_wait([&] { err = work_->gl().set_environment(std::move(faces)); });
      }
      if (err)
        log_warning("state: the saved environment was not restored: " + err->detail);
      else
        shown.environment = kept_upload(*saved->environment->body, saved->environment->version, budget_);
      parts += "; environment " + ms_since(environment_started);
    }
    std::tie(shown.pose_index, shown.scene_index) = kiosk_->restore_pose(saved->pose_index, saved->scene_index);
    log_info("state: restored" + std::string(shown.scene ? " the scene" : "") +
             (shown.environment ? ", the environment" : "") + ", pose " + std::to_string(shown.pose_index) + ", " +
             std::to_string(shown.kept_meshes.size()) + " kept mesh(es) in " + ms_since(started) + parts);
  }
  state_->start(std::move(shown));
}

}  // namespace envmap::server
