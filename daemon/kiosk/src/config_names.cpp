#include <variant>

#include "common/enum_names.h"
#include "kiosk/config.h"

namespace envmap::kiosk {

std::string_view action_name(GpioAction a) {
  static constexpr EnumName<GpioAction> names[] = {{GpioAction::NextScene, "next-scene"},
                                                   {GpioAction::NextPose, "next-pose"},
                                                   {GpioAction::ReloadEnvironment, "reload-environment"}};
  return name_of(names, a, "?");
}

std::string_view output_mode_name(GpioOutputMode m) {
  return m == GpioOutputMode::Heartbeat ? "heartbeat" : "rendering";
}

std::string_view camera_mode_name(CameraMode m) {
  return m == CameraMode::FisheyeUpperHemisphere ? "fisheye-upper-hemisphere" : "single-face";
}

std::string_view scene_mesh_name(const SceneMesh& m) {
  static constexpr std::string_view names[] = {"uv-sphere", "icosphere", "torus", "smooth-cube"};
  return names[m.index()];
}

}  // namespace envmap::kiosk
