// Whether this machine has the hardware a real kiosk backend would open. The libgpiod and libcamera
// suites run the real backends, and expect their "nothing there" errors only where /dev has no such
// device; the one scan of /dev both use.
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

namespace kiosk_test {

// A node in /dev whose name starts with `prefix` ("gpiochip", "video").
inline bool has_device_node(const std::string& prefix) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) return true;
  return false;
}

}  // namespace kiosk_test
