// FakeGpioBackend: a chip of a given name and line count in memory. Tests inject edges and read what
// the controller drove on the outputs; it fails like the real one for a missing chip or line.
#pragma once

#include <map>
#include <vector>

#include "common/unique_fd.h"
#include "kiosk/gpio_backend.h"

namespace envmap::kiosk {

class FakeGpioBackend : public GpioBackend {
 public:
  FakeGpioBackend(std::string chip_name, unsigned num_lines);

  Status open_chip(const std::string& chip, const std::string& consumer) override;
  Status request_input(unsigned line, bool active_low) override;
  Status request_output(unsigned line, bool active_low, bool initially_active) override;
  Status set_output(unsigned line, bool active) override;
  int event_fd() const override { return event_.get(); }
  Result<std::vector<GpioEdge>> read_edges() override;

  // Test side.
  void inject(GpioEdge edge);  // queues an edge on a requested input and makes event_fd readable
  bool output(unsigned line) const { return outputs_.at(line).back(); }
  const std::vector<bool>& output_history(unsigned line) const { return outputs_.at(line); }
  bool opened() const { return opened_; }
  size_t calls() const { return calls_; }  // every backend call, to prove an unconfigured GPIO makes none

 private:
  std::string chip_name_;
  unsigned num_lines_;
  bool opened_ = false;
  size_t calls_ = 0;
  UniqueFd event_;
  std::vector<unsigned> inputs_;
  std::map<unsigned, std::vector<bool>> outputs_;
  std::vector<GpioEdge> pending_;
};

}  // namespace envmap::kiosk
