// GpioBackend: the few GPIO operations the kiosk needs, so the controller can run on libgpiod or on a
// fake. Values are logical: an active-low line reads "active" when it is electrically low.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "common/result.h"

namespace envmap::kiosk {

struct GpioEdge {
  unsigned line = 0;
  bool active = false;                   // the line became active (logical level after the edge)
  std::chrono::nanoseconds timestamp{};  // the kernel's event time; only differences are used
};

class GpioBackend {
 public:
  virtual ~GpioBackend() = default;
  // Opens the chip (name, path, label or number). The error names the chip.
  virtual Status open_chip(const std::string& chip, const std::string& consumer) = 0;
  // Requests a line as an input reporting both edges. The error names the line and the chip.
  virtual Status request_input(unsigned line, bool active_low) = 0;
  virtual Status request_output(unsigned line, bool active_low, bool initially_active) = 0;
  virtual Status set_output(unsigned line, bool active) = 0;
  // Readable while edges are pending; -1 before any input is requested.
  virtual int event_fd() const = 0;
  // Every pending edge, without blocking, in arrival order per line.
  virtual Result<std::vector<GpioEdge>> read_edges() = 0;
};

// The libgpiod 1.6 backend, or, in a build without libgpiod (ENVMAP_WITH_GPIOD=off or not found),
// one whose open_chip fails with "built without libgpiod" so a configured [gpio] is a clear error.
std::unique_ptr<GpioBackend> make_gpiod_backend();
bool built_with_gpiod();

}  // namespace envmap::kiosk
