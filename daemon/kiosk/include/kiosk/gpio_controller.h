// GpioController: the [gpio] section at work. Debounced input edges become actions (a callback the
// daemon provides); outputs show a heartbeat or whether a render is in progress.
//
// Debounce is leading-edge: an active edge fires its action at once if the line has been quiet (no
// edge either way) for debounce_ms before it. A press reacts without delay, contact bounce after it
// and the bounce of the release are swallowed, and no timer is needed. (libgpiod 1.6 / the v1 kernel
// ABI has no hardware debounce.)
//
// For the event loop: fd() is one pollable fd (line events and the heartbeat timer together);
// when it is readable call dispatch().
#pragma once

#include <functional>
#include <memory>

#include "kiosk/config.h"
#include "kiosk/gpio_backend.h"
#include "kiosk/poll_set.h"

namespace envmap::kiosk {

class GpioController {
 public:
  using ActionHandler = std::function<void(GpioAction action, unsigned line)>;

  GpioController(GpioConfig config, std::unique_ptr<GpioBackend> backend, ActionHandler on_action);

  // Opens the chip and requests every configured line; outputs start inactive. A missing chip or
  // line is an error that names it: the daemon should refuse to start.
  Status start();
  int fd() const { return poll_ ? poll_->fd() : -1; }
  // Handles whatever is ready: edges (debounced into actions) and heartbeat ticks.
  Status dispatch();
  // The render scheduler says when it starts and finishes a render: drives "rendering" outputs.
  Status set_rendering(bool rendering);

  // The parts of dispatch(), for tests and for a loop that owns its timers.
  void handle_edges(const std::vector<GpioEdge>& edges);
  Status heartbeat_tick(size_t output_index);  // toggles outputs[output_index] (a heartbeat output)

  uint64_t actions_fired() const { return actions_fired_; }
  uint64_t edges_ignored() const { return edges_ignored_; }

 private:
  struct InputState {
    GpioInputConfig config;
    bool seen_edge = false;
    std::chrono::nanoseconds last_edge{};
  };
  GpioConfig config_;
  std::unique_ptr<GpioBackend> backend_;
  ActionHandler on_action_;
  std::vector<InputState> inputs_;
  std::optional<PollSet> poll_;
  struct Heartbeat {
    size_t output_index = 0;
    UniqueFd timer;
    bool level = false;
  };
  std::vector<Heartbeat> heartbeats_;  // PollSet tag i + 1 is heartbeats_[i]; tag 0 the line events
  uint64_t actions_fired_ = 0;
  uint64_t edges_ignored_ = 0;
};

}  // namespace envmap::kiosk
