// Built without libgpiod (ENVMAP_WITH_GPIOD=off, or auto without libgpiod-dev): a backend that says so,
// so a configuration naming [gpio] fails at start-up with the reason instead of silently doing nothing.
#include "kiosk/gpio_backend.h"

namespace envmap::kiosk {
namespace {

class UnavailableGpioBackend : public GpioBackend {
 public:
  Status open_chip(const std::string& chip, const std::string&) override {
    return Error{"gpio chip \"" + chip +
                 "\": envmapd was built without libgpiod (ENVMAP_WITH_GPIOD); remove [gpio] or rebuild"};
  }
  Status request_input(unsigned, bool) override { return unavailable(); }
  Status request_output(unsigned, bool, bool) override { return unavailable(); }
  Status set_output(unsigned, bool) override { return unavailable(); }
  int event_fd() const override { return -1; }
  Result<std::vector<GpioEdge>> read_edges() override { return unavailable().error(); }

 private:
  static Status unavailable() { return Error{"gpio: envmapd was built without libgpiod"}; }
};

}  // namespace

std::unique_ptr<GpioBackend> make_gpiod_backend() { return std::make_unique<UnavailableGpioBackend>(); }
bool built_with_gpiod() { return false; }

}  // namespace envmap::kiosk
