// Built without libcamera (ENVMAP_WITH_LIBCAMERA=off, or auto without libcamera-dev): --list-cameras
// and a configured [camera] fail with the reason.
#include "kiosk/camera_source.h"

namespace envmap::kiosk {
namespace {

const char* kWhy = "envmapd was built without libcamera (ENVMAP_WITH_LIBCAMERA)";

class UnavailableCameraSource : public CameraSource {
 public:
  Status start() override { return Error{std::string("camera: ") + kWhy + "; remove [camera] or rebuild"}; }
  void stop() override {}
  int fd() const override { return -1; }
  Status request_capture() override { return Error{std::string("camera: ") + kWhy}; }
  std::optional<Image> take_frame() override { return std::nullopt; }
  std::string description() const override { return "no camera support"; }
};

}  // namespace

Result<std::vector<CameraInfo>> list_cameras() { return Error{std::string("cannot list cameras: ") + kWhy}; }
std::unique_ptr<CameraSource> make_libcamera_source(const CameraConfig&) {
  return std::make_unique<UnavailableCameraSource>();
}
bool built_with_libcamera() { return false; }

}  // namespace envmap::kiosk
