// CameraSource: single RGBA8 captures on request, delivered through a pollable fd.
//
// The feeder asks for one capture per refresh tick (and only when a fed face is in use), so a source
// never streams frames nobody looks at: request_capture() queues one capture, fd() becomes readable
// when it completes, take_frame() hands it over.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/result.h"
#include "geometry/image.h"
#include "kiosk/config.h"

namespace envmap::kiosk {

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  // Finds, acquires and configures the camera and starts it. No camera (or not the configured one)
  // is an error saying so, returned at once.
  virtual Status start() = 0;
  virtual void stop() = 0;
  virtual int fd() const = 0;  // readable while a completed capture waits in take_frame()
  // Queues one capture; a request while one is in flight is merged into it.
  virtual Status request_capture() = 0;
  virtual std::optional<Image> take_frame() = 0;
  virtual std::string description() const = 0;  // for the log: "camera <id>: 1280x960 YUYV"
};

struct CameraInfo {
  std::string id;        // what [camera] id takes
  std::string model;     // may be empty
  std::string location;  // "front", "back", "external" or empty
};

// libcamera's cameras, for envmapd --list-cameras. In a build without libcamera: an error saying so.
Result<std::vector<CameraInfo>> list_cameras();
// The --list-cameras text: one camera per line, or a sentence saying there is none.
std::string format_camera_list(const std::vector<CameraInfo>& cameras);

// The libcamera source for [camera] (or, without libcamera, one whose start() says so).
std::unique_ptr<CameraSource> make_libcamera_source(const CameraConfig& config);
bool built_with_libcamera();

}  // namespace envmap::kiosk
