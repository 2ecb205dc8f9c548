#include "kiosk/camera_source.h"

namespace envmap::kiosk {

std::string format_camera_list(const std::vector<CameraInfo>& cameras) {
  if (cameras.empty()) return "no cameras found\n";
  std::string out;
  for (const CameraInfo& c : cameras) {
    out += c.id;
    if (!c.model.empty()) out += "  model \"" + c.model + "\"";
    if (!c.location.empty()) out += "  " + c.location;
    out += '\n';
  }
  return out;
}

}  // namespace envmap::kiosk
