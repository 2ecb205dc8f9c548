// The kiosk side of the daemon: the service manager's notifications, GPIO buttons and outputs, the
// camera as an environment source, and the kiosk view's pose. Each device is created only when the
// configuration has its section (KioskSettings), through the KioskDevices factories.
#include <string>

#include "server/kiosk_config.h"
#include "server/log.h"
#include "server/server.h"

namespace envmap::server {

namespace {

// Without a service manager hook (tests, KioskDevices{}): every notification goes nowhere.
class NullNotifier : public kiosk::Notifier {
 public:
  void ready() override {}
  void status(std::string_view) override {}
  void watchdog() override {}
  void reloading() override {}
  void stopping() override {}
  std::optional<std::chrono::microseconds> watchdog_interval() const override { return std::nullopt; }
};

bool same(const protocol::Vec3f& a, const glm::vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
protocol::Vec3f wire(const glm::vec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

Status Server::start_notifier() {
  if (devices_.notifier) notifier_ = devices_.notifier();
  if (!notifier_) notifier_ = std::make_unique<NullNotifier>();
  notifier_->status("starting");
  return ok_status();
}

Status Server::start_devices() {
  if (const std::optional<kiosk::GpioConfig>& g = config_.kiosk.gpio) {
    notifier_->status("opening GPIO chip " + g->chip);
    std::unique_ptr<kiosk::GpioBackend> backend = devices_.gpio ? devices_.gpio() : nullptr;
    if (!backend) return Error{"[gpio]: this daemon was started without a GPIO backend"};
    gpio_ = std::make_unique<kiosk::GpioController>(*g, std::move(backend),
                                                     [this](kiosk::GpioAction a, unsigned line) { on_gpio_action(a, line); });
    if (Status s = gpio_->start(); !s) return Error{"[gpio] chip \"" + g->chip + "\": " + s.error().message};
    if (gpio_->fd() >= 0) {
      auto t = loop_->add(gpio_->fd(), EPOLLIN, [this](uint32_t) {
        if (Status s = gpio_->dispatch(); !s) log_warning("GPIO: " + s.error().message);
      });
      if (!t) return t.error();
    }
    log_info("GPIO: chip " + g->chip + ", " + std::to_string(g->inputs.size()) + " input(s), " + std::to_string(g->outputs.size()) +
             " output(s)");
  }
  if (const std::optional<kiosk::CameraConfig>& c = config_.kiosk.camera) {
    notifier_->status("starting the camera");
    camera_source_ = devices_.camera ? devices_.camera(*c) : nullptr;
    if (!camera_source_) return Error{"[camera]: this daemon was started without a camera backend"};
    camera_ = std::make_unique<kiosk::CameraFaceFeeder>(*c, *camera_source_);
    if (Status s = camera_->start(); !s) return Error{"[camera]: " + s.error().message};
    Result<EventLoop::Token> t = loop_->add(camera_->fd(), EPOLLIN, [this](uint32_t) { on_camera_ready(); });
    if (!t) return t.error();
    camera_token_ = t.value();
    log_info("camera: " + camera_source_->description() + ", feeding " + std::to_string(kiosk::fed_faces(*c).count()) + " face(s)");
  }
  return ok_status();
}

Status Server::load_configured_scene() {
  Status loaded = ok_status();
  const std::optional<protocol::SelectScene> configured = config_.kiosk.scene;
  gl_thread_->run_and_wait([&] { loaded = gl_->load_scene(configured); });
  scene_cycle_ = scene_cycle(configured ? configured->object : protocol::SceneObject{protocol::UvSphereParams{}});
  scene_index_ = 0;
  return loaded;
}

void Server::select_scene_object(const protocol::SceneObject& object, std::function<void(bool)> done) {
  protocol::SelectScene request = config_.kiosk.scene.value_or(protocol::SelectScene{});
  request.object = object;
  ++jobs_in_flight_;
  gl_thread_->post([this, request, done] {
    std::optional<protocol::MessageError> err = gl_->select(request, nullptr);
    mailbox_->post([this, err, done] {
      --jobs_in_flight_;
      if (err) log_warning("scene: " + err->detail);
      done(!err);
    });
  });
}

void Server::on_gpio_action(kiosk::GpioAction action, unsigned line) {
  log_info("GPIO line " + std::to_string(line) + ": " + std::string(kiosk::action_name(action)));
  switch (action) {
    case kiosk::GpioAction::NextScene: return next_scene();
    case kiosk::GpioAction::NextPose: return next_pose();
    case kiosk::GpioAction::ReloadEnvironment: return reload_environment();
  }
}

void Server::next_scene() {
  const size_t next = (scene_index_ + 1) % scene_cycle_.size();
  select_scene_object(scene_cycle_[next], [this, next](bool selected) {
    if (!selected) return;
    scene_index_ = next;
    notifier_->status("ready: scene " + std::to_string(next + 1) + " of " + std::to_string(scene_cycle_.size()));
  });
}

const kiosk::Pose& Server::kiosk_pose() const {
  return pose_index_ == 0 ? config_.kiosk.default_pose : config_.kiosk.presets[pose_index_ - 1];
}

void Server::next_pose() {
  pose_index_ = (pose_index_ + 1) % (config_.kiosk.presets.size() + 1);
  log_info("kiosk pose: " + kiosk_pose().name);
  notifier_->status("ready: pose " + kiosk_pose().name);
}

void Server::reload_environment() {
  // With a camera the environment is what it sees: capture now rather than at the next tick.
  // Without one, the current scene is selected again: the built-in room's faces are re-captured and
  // an uploaded environment is dropped.
  // The camera is driven from the GL thread, like its frames.
  if (camera_) {
    gl_thread_->post([this] {
      if (Status s = camera_->on_refresh_tick(); !s) log_warning("camera: " + s.error().message);
    });
    return;
  }
  select_scene_object(scene_cycle_[scene_index_], [](bool) {});
}

protocol::Render Server::with_kiosk_pose(const protocol::Render& request) const {
  const kiosk::Pose& d = config_.kiosk.default_pose;
  const bool asks_for_default = same(request.eye, d.eye) && same(request.target, d.target) && same(request.up, d.up) &&
                                request.vertical_fov_deg == d.fov_deg;
  if (!asks_for_default || pose_index_ == 0) return request;
  protocol::Render r = request;
  const kiosk::Pose& p = kiosk_pose();
  r.eye = wire(p.eye);
  r.target = wire(p.target);
  r.up = wire(p.up);
  r.vertical_fov_deg = p.fov_deg;
  return r;
}

void Server::on_camera_ready() {
  // The frame is taken on the GL thread (GlWorker::camera_frame, where the scene's faces are); until
  // it has been, the camera's fd is not watched, so a ready frame does not wake the loop again.
  if (camera_job_in_flight_) return;
  camera_job_in_flight_ = true;
  if (Status s = loop_->modify(camera_token_, 0); !s) log_warning("camera: " + s.error().message);
  gl_thread_->post([this] {
    gl_->camera_frame(*camera_);
    mailbox_->post([this] {
      camera_job_in_flight_ = false;
      if (Status s = loop_->modify(camera_token_, EPOLLIN); !s) log_warning("camera: " + s.error().message);
    });
  });
}

void Server::set_rendering_output(bool on) {
  if (!gpio_) return;
  if (Status s = gpio_->set_rendering(on); !s) log_debug("GPIO: " + s.error().message);
}

}  // namespace envmap::server
