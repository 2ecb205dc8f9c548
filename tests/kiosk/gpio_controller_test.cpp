// GpioController through the fake backend: debounced actions, outputs, start-up errors.
#include <poll.h>

#include <gtest/gtest.h>

#include "kiosk/fake_gpio_backend.h"
#include "kiosk/gpio_controller.h"

using namespace envmap;
using namespace envmap::kiosk;
using namespace std::chrono_literals;

namespace {

GpioConfig two_buttons_and_leds() {
  GpioConfig g;
  g.chip = "gpiochip0";
  g.inputs = {{.line = 17, .active_low = true, .debounce_ms = 30, .action = GpioAction::NextPose},
              {.line = 18, .active_low = false, .debounce_ms = 30, .action = GpioAction::ReloadEnvironment}};
  g.outputs = {{.line = 27, .mode = GpioOutputMode::Heartbeat, .period_ms = 20},
               {.line = 22, .mode = GpioOutputMode::Rendering}};
  return g;
}

struct Rig {
  FakeGpioBackend* fake = nullptr;
  std::vector<std::pair<GpioAction, unsigned>> actions;
  std::unique_ptr<GpioController> controller;

  explicit Rig(GpioConfig config, std::string chip = "gpiochip0", unsigned lines = 32) {
    auto backend = std::make_unique<FakeGpioBackend>(std::move(chip), lines);
    fake = backend.get();
    controller = std::make_unique<GpioController>(
        std::move(config), std::move(backend), [this](GpioAction a, unsigned line) { actions.emplace_back(a, line); });
  }
};

bool readable(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  return poll(&p, 1, timeout_ms) == 1;
}

}  // namespace

TEST(GpioController, PressFiresItsActionThroughThePollableFd) {
  Rig rig(two_buttons_and_leds());
  ASSERT_TRUE(rig.controller->start().ok());
  ASSERT_GE(rig.controller->fd(), 0);
  rig.fake->inject({17, true, 1000ms});
  ASSERT_TRUE(readable(rig.controller->fd(), 1000));
  ASSERT_TRUE(rig.controller->dispatch().ok());
  ASSERT_EQ(rig.actions.size(), 1u);
  EXPECT_EQ(rig.actions[0].first, GpioAction::NextPose);
  EXPECT_EQ(rig.actions[0].second, 17u);
}

TEST(GpioController, BounceOnPressAndReleaseIsSwallowed) {
  Rig rig(two_buttons_and_leds());
  ASSERT_TRUE(rig.controller->start().ok());
  // Press at 1 s with 3 ms of bounce, hold, release at 1.3 s with bounce.
  rig.controller->handle_edges({{17, true, 1000ms},
                                {17, false, 1001ms},
                                {17, true, 1002ms},
                                {17, false, 1003ms},
                                {17, true, 1004ms},
                                {17, false, 1300ms},
                                {17, true, 1301ms},
                                {17, false, 1302ms}});
  EXPECT_EQ(rig.actions.size(), 1u);
  EXPECT_EQ(rig.controller->edges_ignored(), 7u);
  // A second press after the line was quiet for the debounce time fires again.
  rig.controller->handle_edges({{17, true, 1400ms}});
  EXPECT_EQ(rig.actions.size(), 2u);
  // A press sooner than debounce_ms after the last edge does not.
  rig.controller->handle_edges({{17, false, 1500ms}, {17, true, 1510ms}});
  EXPECT_EQ(rig.actions.size(), 2u);
}

TEST(GpioController, LinesAreDebouncedIndependently) {
  Rig rig(two_buttons_and_leds());
  ASSERT_TRUE(rig.controller->start().ok());
  rig.controller->handle_edges({{17, true, 1000ms}, {18, true, 1001ms}});
  ASSERT_EQ(rig.actions.size(), 2u);
  EXPECT_EQ(rig.actions[1].first, GpioAction::ReloadEnvironment);
}

TEST(GpioController, HeartbeatTogglesFromItsTimer) {
  Rig rig(two_buttons_and_leds());
  ASSERT_TRUE(rig.controller->start().ok());
  EXPECT_FALSE(rig.fake->output(27));  // outputs start inactive
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(readable(rig.controller->fd(), 1000));
    ASSERT_TRUE(rig.controller->dispatch().ok());
  }
  const auto& history = rig.fake->output_history(27);
  ASSERT_GE(history.size(), 4u);
  EXPECT_EQ(history[1], true);
  EXPECT_EQ(history[2], false);
  EXPECT_EQ(history[3], true);
  EXPECT_TRUE(rig.actions.empty());
}

TEST(GpioController, RenderingOutputFollowsTheScheduler) {
  Rig rig(two_buttons_and_leds());
  ASSERT_TRUE(rig.controller->start().ok());
  ASSERT_TRUE(rig.controller->set_rendering(true).ok());
  EXPECT_TRUE(rig.fake->output(22));
  ASSERT_TRUE(rig.controller->set_rendering(false).ok());
  EXPECT_FALSE(rig.fake->output(22));
  EXPECT_FALSE(rig.fake->output(27));  // the heartbeat line is not a rendering line
}

TEST(GpioController, MissingChipIsAStartUpErrorNamingIt) {
  Rig rig(two_buttons_and_leds(), "gpiochip1");
  Status st = rig.controller->start();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("\"gpiochip0\""), std::string::npos) << st.error().message;
}

TEST(GpioController, MissingLineIsAStartUpErrorNamingIt) {
  Rig rig(two_buttons_and_leds(), "gpiochip0", 18);  // lines 0..17: 18 and 27 do not exist
  Status st = rig.controller->start();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("gpio line 18 does not exist on gpiochip0"), std::string::npos)
      << st.error().message;
}
