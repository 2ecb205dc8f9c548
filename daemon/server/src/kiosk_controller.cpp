// The kiosk controller (kiosk_controller.h): GPIO buttons and outputs, the camera as an environment
// source, the scene cycle and the kiosk view's pose.
#include "server/kiosk_controller.h"

#include <string>

#include "common/log.h"
#include "server/kiosk_config.h"
#include "server/state_recording.h"

namespace envmap::server {

namespace {

bool same(const protocol::Vec3f& a, const glm::vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
protocol::Vec3f wire(const glm::vec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

KioskController::KioskController(KioskSettings settings, const KioskDevices& devices, EventLoop& loop, WorkQueue& work,
                                 kiosk::Notifier& notifier)
    : settings_(std::move(settings)), devices_(devices), loop_(loop), work_(work), notifier_(notifier) {}

Status KioskController::start_devices() {
  if (const std::optional<kiosk::GpioConfig>& g = settings_.gpio) {
    notifier_.status("opening GPIO chip " + g->chip);
    std::unique_ptr<kiosk::GpioBackend> backend = devices_.gpio ? devices_.gpio() : nullptr;
    if (!backend) return Error{"[gpio]: this daemon was started without a GPIO backend"};
    gpio_ = std::make_unique<kiosk::GpioController>(
        *g, std::move(backend), [this](kiosk::GpioAction a, unsigned line) { on_gpio_action(a, line); });
    if (Status s = gpio_->start(); !s) return Error{"[gpio] chip \"" + g->chip + "\": " + s.error().message};
    if (gpio_->fd() >= 0) {
      auto t = loop_.add(gpio_->fd(), EPOLLIN, [this](uint32_t) {
        if (Status s = gpio_->dispatch(); !s) log_warning("GPIO: " + s.error().message);
      });
      if (!t) return t.error();
    }
    log_info("GPIO: chip " + g->chip + ", " + std::to_string(g->inputs.size()) + " input(s), " +
             std::to_string(g->outputs.size()) + " output(s)");
  }
  if (const std::optional<kiosk::CameraConfig>& c = settings_.camera) {
    notifier_.status("starting the camera");
    camera_source_ = devices_.camera ? devices_.camera(*c) : nullptr;
    if (!camera_source_) return Error{"[camera]: this daemon was started without a camera backend"};
    camera_ = std::make_unique<kiosk::CameraFaceFeeder>(*c, *camera_source_);
    if (Status s = camera_->start(); !s) return Error{"[camera]: " + s.error().message};
    Result<EventLoop::Token> t = loop_.add(camera_->fd(), EPOLLIN, [this](uint32_t) { on_camera_ready(); });
    if (!t) return t.error();
    camera_token_ = t.value();
    log_info("camera: " + camera_source_->description() + ", feeding " + std::to_string(kiosk::fed_faces(*c).count()) +
             " face(s)");
  }
  return ok_status();
}

Status KioskController::load_configured_scene() {
  Status loaded = ok_status();
  const std::optional<protocol::SelectScene> configured = settings_.scene;
  work_.gl_thread().run_and_wait([&] { loaded = work_.gl().load_scene(configured); });
  reset_scene_cycle();
  return loaded;
}

void KioskController::reset_scene_cycle() {
  scene_cycle_ =
      scene_cycle(settings_.scene ? settings_.scene->object : protocol::SceneObject{protocol::UvSphereParams{}});
  scene_index_ = 0;
}

void KioskController::apply_settings(KioskSettings settings) {
  // Only what a running daemon can change: the scene and the poses. GPIO, camera, sockets and GL
  // stay as started (a restart applies them).
  settings_.scene = std::move(settings.scene);
  settings_.default_pose = settings.default_pose;
  settings_.presets = std::move(settings.presets);
  pose_index_ = 0;
}

void KioskController::reload_scene(std::function<void()> done) {
  // The scene is the GL thread's: it reloads there.
  const std::optional<protocol::SelectScene> configured = settings_.scene;
  work_.run_on_gl(
      [configured, state = state_](GlWorker& gl) {
        Status s = gl.load_scene(configured);
        record_configured_scene(state);  // SIGHUP returns to the configuration (state_recording.h)
        return s;
      },
      [this, done](const Status& s) {
        if (!s)
          log_error("SIGHUP: reloading the configured scene failed, the built-in default is shown: " +
                    s.error().message);
        else
          log_info("SIGHUP: scene and environment reloaded");
        reset_scene_cycle();
        done();
      });
}

void KioskController::select_scene_object(const protocol::SceneObject& object, std::function<void(bool)> done) {
  protocol::SelectScene request = settings_.scene.value_or(protocol::SelectScene{});
  request.object = object;
  work_.run_on_gl(
      [request, state = state_](GlWorker& gl) {
        std::optional<protocol::MessageError> err = gl.select(request, nullptr);
        if (!err) record_scene(state, request, nullptr);
        return err;
      },
      [done](const std::optional<protocol::MessageError>& err) {
        if (err) log_warning("scene: " + err->detail);
        done(!err);
      });
}

void KioskController::on_gpio_action(kiosk::GpioAction action, unsigned line) {
  log_info("GPIO line " + std::to_string(line) + ": " + std::string(kiosk::action_name(action)));
  switch (action) {
    case kiosk::GpioAction::NextScene: return next_scene();
    case kiosk::GpioAction::NextPose: return next_pose();
    case kiosk::GpioAction::ReloadEnvironment: return reload_environment();
  }
}

void KioskController::next_scene() {
  const size_t next = (scene_index_ + 1) % scene_cycle_.size();
  select_scene_object(scene_cycle_[next], [this, next](bool selected) {
    if (!selected) return;
    scene_index_ = next;
    record_scene_index(state_, static_cast<uint32_t>(next));
    notifier_.status("ready: scene " + std::to_string(next + 1) + " of " + std::to_string(scene_cycle_.size()));
  });
}

std::pair<uint32_t, uint32_t> KioskController::restore_pose(uint32_t pose_index, uint32_t scene_index) {
  pose_index_ = pose_index <= settings_.presets.size() ? pose_index : 0;
  scene_index_ = scene_index < scene_cycle_.size() ? scene_index : 0;
  return {static_cast<uint32_t>(pose_index_), static_cast<uint32_t>(scene_index_)};
}

const kiosk::Pose& KioskController::pose() const {
  return pose_index_ == 0 ? settings_.default_pose : settings_.presets[pose_index_ - 1];
}

void KioskController::next_pose() {
  pose_index_ = (pose_index_ + 1) % (settings_.presets.size() + 1);
  record_pose(state_, static_cast<uint32_t>(pose_index_));
  log_info("kiosk pose: " + pose().name);
  notifier_.status("ready: pose " + pose().name);
}

void KioskController::reload_environment() {
  // With a camera the environment is what it sees: capture now rather than at the next tick.
  // Without one, the current scene is selected again: the built-in room's faces are re-captured and
  // an uploaded environment is dropped.
  // The camera is driven from the GL thread, like its frames.
  if (camera_) {
    work_.gl_thread().post([this] {
      if (Status s = camera_->on_refresh_tick(); !s) log_warning("camera: " + s.error().message);
    });
    return;
  }
  select_scene_object(scene_cycle_[scene_index_], [](bool) {});
}

protocol::Render KioskController::with_kiosk_pose(const protocol::Render& request) const {
  const kiosk::Pose& d = settings_.default_pose;
  const bool asks_for_default = same(request.eye, d.eye) && same(request.target, d.target) && same(request.up, d.up) &&
                                request.vertical_fov_deg == d.fov_deg;
  const bool exact = request.quality && (request.quality->flags & protocol::kQualityExactPose) != 0;
  if (!asks_for_default || pose_index_ == 0 || exact) return request;
  protocol::Render r = request;
  const kiosk::Pose& p = pose();
  r.eye = wire(p.eye);
  r.target = wire(p.target);
  r.up = wire(p.up);
  r.vertical_fov_deg = p.fov_deg;
  return r;
}

void KioskController::on_camera_ready() {
  // The frame is taken on the GL thread (GlWorker::camera_frame, where the scene's faces are); until
  // it has been, the camera's fd is not watched, so a ready frame does not wake the loop again.
  if (camera_job_in_flight_) return;
  camera_job_in_flight_ = true;
  if (Status s = loop_.modify(camera_token_, 0); !s) log_warning("camera: " + s.error().message);
  work_.gl_thread().post([this] {
    work_.gl().camera_frame(*camera_);
    work_.mailbox().post([this] {
      camera_job_in_flight_ = false;
      if (Status s = loop_.modify(camera_token_, EPOLLIN); !s) log_warning("camera: " + s.error().message);
    });
  });
}

void KioskController::set_rendering_output(bool on) {
  if (!gpio_) return;
  if (Status s = gpio_->set_rendering(on); !s) log_debug("GPIO: " + s.error().message);
}

}  // namespace envmap::server
