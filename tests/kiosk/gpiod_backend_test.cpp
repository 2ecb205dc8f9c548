// The real libgpiod backend on this machine. Build machines and CI have no GPIO chip, which is
// exactly the start-up error to check: it must name the chip, not fail vaguely or hang.
#include <gtest/gtest.h>

#include <filesystem>

#include "device_nodes.h"
#include "kiosk/gpio_backend.h"
#include "kiosk/gpio_controller.h"

using namespace envmap::kiosk;

TEST(GpiodBackend, AbsentChipIsAClearErrorNamingIt) {
  auto backend = make_gpiod_backend();
  const std::string chip = kiosk_test::has_device_node("gpiochip") ? "envmapd-no-such-chip" : "gpiochip0";
  envmap::Status st = backend->open_chip(chip, "envmapd-test");
  ASSERT_FALSE(st.ok());
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("\"" + chip + "\""), std::string::npos) << m;
  if (built_with_gpiod()) {
    if (!kiosk_test::has_device_node("gpiochip")) {
      EXPECT_NE(m.find("no GPIO chip exists"), std::string::npos) << m;
    }
  } else {
    EXPECT_NE(m.find("built without libgpiod"), std::string::npos) << m;
  }
}

TEST(GpiodBackend, ControllerStartFailsWithTheChipError) {
  GpioConfig g;
  g.chip = "gpiochip9";
  g.inputs = {{.line = 3, .action = GpioAction::NextScene}};
  GpioController controller(g, make_gpiod_backend(), [](GpioAction, unsigned) {});
  envmap::Status st = controller.start();
  if (kiosk_test::has_device_node("gpiochip") && std::filesystem::exists("/dev/gpiochip9"))
    GTEST_SKIP() << "this machine has a gpiochip9";
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("gpiochip9"), std::string::npos) << st.error().message;
}
