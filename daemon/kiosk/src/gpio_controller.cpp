#include "kiosk/gpio_controller.h"

namespace envmap::kiosk {

namespace {
constexpr uint32_t kEdgesTag = 0;
// PollSet reports up to 32 tags; tag 0 is the line events.
constexpr size_t kMaxHeartbeats = 31;
}  // namespace

GpioController::GpioController(GpioConfig config, std::unique_ptr<GpioBackend> backend, ActionHandler on_action)
    : config_(std::move(config)), backend_(std::move(backend)), on_action_(std::move(on_action)) {}

Status GpioController::start() {
  if (Status st = backend_->open_chip(config_.chip, config_.consumer); !st) return st;
  for (const GpioInputConfig& in : config_.inputs) {
    if (Status st = backend_->request_input(in.line, in.active_low); !st) return st;
    inputs_.push_back({in});
  }
  Result<PollSet> poll = PollSet::create();
  if (!poll) return poll.error();
  poll_.emplace(std::move(poll.value()));
  if (!config_.inputs.empty()) {
    if (Status st = poll_->add(backend_->event_fd(), kEdgesTag); !st) return st;
  }
  for (size_t i = 0; i < config_.outputs.size(); ++i) {
    const GpioOutputConfig& out = config_.outputs[i];
    if (Status st = backend_->request_output(out.line, out.active_low, false); !st) return st;
    if (out.mode != GpioOutputMode::Heartbeat) continue;
    if (heartbeats_.size() == kMaxHeartbeats) return Error{"gpio: at most 31 heartbeat outputs"};
    Result<UniqueFd> timer = make_periodic_timer(std::chrono::milliseconds(out.period_ms));
    if (!timer) return timer.error();
    if (Status st = poll_->add(timer->get(), static_cast<uint32_t>(heartbeats_.size() + 1)); !st) return st;
    heartbeats_.push_back({i, std::move(timer.value()), false});
  }
  return ok_status();
}

Status GpioController::dispatch() {
  if (!poll_) return Error{"gpio: dispatch() before start()"};
  Result<uint32_t> ready = poll_->ready_mask();
  if (!ready) return ready.error();
  if (ready.value() & (1u << kEdgesTag)) {
    Result<std::vector<GpioEdge>> edges = backend_->read_edges();
    if (!edges) return edges.error();
    handle_edges(edges.value());
  }
  for (size_t i = 0; i < heartbeats_.size(); ++i) {
    if (!(ready.value() & (1u << (i + 1)))) continue;
    // Several expirations (the loop was busy) still mean one toggle: the LED shows liveness, not time.
    if (drain_timer(heartbeats_[i].timer.get()) == 0) continue;
    if (Status st = heartbeat_tick(heartbeats_[i].output_index); !st) return st;
  }
  return ok_status();
}

void GpioController::handle_edges(const std::vector<GpioEdge>& edges) {
  for (const GpioEdge& e : edges) {
    InputState* state = nullptr;
    for (InputState& s : inputs_)
      if (s.config.line == e.line) state = &s;
    if (!state) continue;  // not ours: cannot happen with the real backend
    const auto quiet_for = std::chrono::milliseconds(state->config.debounce_ms);
    const bool quiet = !state->seen_edge || e.timestamp - state->last_edge >= quiet_for;
    state->seen_edge = true;
    state->last_edge = e.timestamp;
    if (e.active && quiet) {
      ++actions_fired_;
      on_action_(state->config.action, e.line);
    } else {
      ++edges_ignored_;
    }
  }
}

Status GpioController::heartbeat_tick(size_t output_index) {
  for (Heartbeat& h : heartbeats_) {
    if (h.output_index != output_index) continue;
    h.level = !h.level;
    return backend_->set_output(config_.outputs[output_index].line, h.level);
  }
  return Error{"gpio: output " + std::to_string(output_index) + " is not a heartbeat output"};
}

Status GpioController::set_rendering(bool rendering) {
  for (const GpioOutputConfig& out : config_.outputs) {
    if (out.mode != GpioOutputMode::Rendering) continue;
    if (Status st = backend_->set_output(out.line, rendering); !st) return st;
  }
  return ok_status();
}

}  // namespace envmap::kiosk
