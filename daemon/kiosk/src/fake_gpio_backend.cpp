#include "kiosk/fake_gpio_backend.h"

#include <algorithm>

#include "kiosk/poll_set.h"

namespace envmap::kiosk {

FakeGpioBackend::FakeGpioBackend(std::string chip_name, unsigned num_lines)
    : chip_name_(std::move(chip_name)), num_lines_(num_lines) {
  Result<UniqueFd> flag = make_event_flag();
  if (flag) event_ = std::move(flag.value());
}

Status FakeGpioBackend::open_chip(const std::string& chip, const std::string&) {
  ++calls_;
  if (chip != chip_name_)
    return Error{"gpio chip \"" + chip + "\": no such GPIO chip (fake has \"" + chip_name_ + "\")"};
  opened_ = true;
  return ok_status();
}

Status FakeGpioBackend::request_input(unsigned line, bool) {
  ++calls_;
  if (!opened_ || line >= num_lines_)
    return Error{"gpio line " + std::to_string(line) + " does not exist on " + chip_name_ + " (it has " +
                 std::to_string(num_lines_) + " lines)"};
  inputs_.push_back(line);
  return ok_status();
}

Status FakeGpioBackend::request_output(unsigned line, bool, bool initially_active) {
  ++calls_;
  if (!opened_ || line >= num_lines_)
    return Error{"gpio line " + std::to_string(line) + " does not exist on " + chip_name_ + " (it has " +
                 std::to_string(num_lines_) + " lines)"};
  outputs_[line] = {initially_active};
  return ok_status();
}

Status FakeGpioBackend::set_output(unsigned line, bool active) {
  ++calls_;
  auto it = outputs_.find(line);
  if (it == outputs_.end()) return Error{"gpio line " + std::to_string(line) + " is not an output"};
  it->second.push_back(active);
  return ok_status();
}

Result<std::vector<GpioEdge>> FakeGpioBackend::read_edges() {
  ++calls_;
  clear_event_flag(event_.get());
  return std::exchange(pending_, {});
}

void FakeGpioBackend::inject(GpioEdge edge) {
  if (std::find(inputs_.begin(), inputs_.end(), edge.line) == inputs_.end()) return;  // not requested
  pending_.push_back(edge);
  signal_event_flag(event_.get());
}

}  // namespace envmap::kiosk
