// The kiosk hardware and service-manager hooks the daemon uses, as factories, so the daemon's tests
// run the real event loop on fakes (FakeGpioBackend, FakeCameraSource, FakeNotifier) and main.cpp
// passes the real ones (KioskDevices::system()).
//
// A factory is called only when the configuration needs it: gpio only with a [gpio] section, camera
// only with a [camera] section, so an unconfigured feature never reaches libgpiod or libcamera.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "common/result.h"
#include "kiosk/camera_source.h"
#include "kiosk/config.h"
#include "kiosk/gpio_backend.h"
#include "kiosk/notifier.h"

namespace envmap::server {

struct KioskDevices {
  std::function<std::unique_ptr<kiosk::GpioBackend>()> gpio;
  std::function<std::unique_ptr<kiosk::CameraSource>(const kiosk::CameraConfig&)> camera;
  // Empty: no service manager (nothing is sent).
  std::function<std::unique_ptr<kiosk::Notifier>()> notifier;
  // Sockets passed by the service manager; empty: none (the daemon binds its own).
  std::function<Result<std::vector<kiosk::PassedSocket>>()> passed_sockets;

  // libgpiod, libcamera, sd_notify and sd_listen_fds.
  static KioskDevices system() {
    return KioskDevices{
        .gpio = [] { return kiosk::make_gpiod_backend(); },
        .camera = [](const kiosk::CameraConfig& c) { return kiosk::make_libcamera_source(c); },
        .notifier = [] { return kiosk::make_systemd_notifier(); },
        .passed_sockets = [] { return kiosk::listen_fds(); },
    };
  }
};

}  // namespace envmap::server
