// The kiosk side of the daemon: GPIO buttons and outputs, the camera as an environment source, the
// configured scene and the scenes a button steps through, and the kiosk view's pose. Each device is
// created only when the configuration has its section (KioskSettings), through the KioskDevices
// factories; a daemon without them has a controller that only holds the default pose and scene.
// Event-loop thread; the scene and the camera's frames are the GL thread's, reached through jobs.
//
// Policies (each documented in envmapd --help and in SPEC.md §10), only for the sections the
// configuration has:
//  * [gpio] buttons step the scene, step the pose or reload the environment; "rendering" outputs
//    are on while a GL render is in flight.
//  * A [camera] feeds environment faces, captured on the GL thread, only while a current view
//    samples them.
//  * The kiosk view: a render that asks for exactly [scene.pose] is rendered from the current kiosk
//    pose (next-pose steps through [scene.pose], then the presets).
//  * SIGHUP re-reads the scene and the poses (the pose goes back to [scene.pose]); GPIO and the
//    camera stay as started.
//  * Saved state (when a StateStore is given): the pose, a button's scene and the scene cycle's place
//    are recorded, and SIGHUP's return to the configuration too (state_recording.h).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "common/event_loop.h"
#include "kiosk/camera_face_feeder.h"
#include "kiosk/gpio_controller.h"
#include "kiosk/notifier.h"
#include "protocol/messages.h"
#include "server/config.h"
#include "server/kiosk_devices.h"
#include "server/state_store.h"
#include "server/work_queue.h"

namespace envmap::server {

class KioskController {
 public:
  // `devices`, `loop`, `work` and `notifier` outlive the controller.
  KioskController(KioskSettings settings, const KioskDevices& devices, EventLoop& loop, WorkQueue& work,
                  kiosk::Notifier& notifier);
  KioskController(const KioskController&) = delete;
  KioskController& operator=(const KioskController&) = delete;

  // Loads the configured scene on the GL thread and waits for it (start-up).
  Status load_configured_scene();
  // Opens the configured GPIO chip and camera and watches them from the loop; a missing one is an
  // error naming it.
  Status start_devices();
  // SIGHUP: takes the re-read scene and poses (the pose goes back to the default one).
  void apply_settings(KioskSettings settings);
  // SIGHUP: reloads the configured scene and environment on the GL thread; `done` runs on the loop
  // once it has.
  void reload_scene(std::function<void()> done);

  // Where the pose and the button's scenes are recorded; null: nowhere.
  void save_state_in(StateStore* store) { state_ = store; }
  // Start-up: the saved pose and place in the scene cycle, where the configuration still has them
  // (0 otherwise); returns the pose index and scene index taken.
  std::pair<uint32_t, uint32_t> restore_pose(uint32_t pose_index, uint32_t scene_index);

  // The pose a render asking for the configured default pose gets now.
  const kiosk::Pose& pose() const;
  // The request as it is drawn: one asking for exactly the default pose gets pose() instead, unless
  // it is a version 3 request with exact_pose (SPEC.md §5.6).
  protocol::Render with_kiosk_pose(const protocol::Render& request) const;
  kiosk::CameraFaceFeeder* camera() const { return camera_.get(); }
  // The "rendering" GPIO outputs.
  void set_rendering_output(bool on);

 private:
  void on_gpio_action(kiosk::GpioAction action, unsigned line);
  void next_scene();
  void next_pose();
  void reload_environment();
  void select_scene_object(const protocol::SceneObject& object, std::function<void(bool)> done);
  void on_camera_ready();
  void reset_scene_cycle();

  KioskSettings settings_;
  const KioskDevices& devices_;
  EventLoop& loop_;
  WorkQueue& work_;
  kiosk::Notifier& notifier_;

  std::unique_ptr<kiosk::GpioController> gpio_;
  std::unique_ptr<kiosk::CameraSource> camera_source_;
  std::unique_ptr<kiosk::CameraFaceFeeder> camera_;
  EventLoop::Token camera_token_ = 0;
  bool camera_job_in_flight_ = false;
  std::vector<protocol::SceneObject> scene_cycle_;
  size_t scene_index_ = 0;
  size_t pose_index_ = 0;  // 0: default_pose, i: presets[i - 1]
  StateStore* state_ = nullptr;
};

}  // namespace envmap::server
