// The libgpiod 1.6 backend (Debian 12's API: gpiod_chip / gpiod_line, the v1 kernel ABI).
//
// Each requested input line has its own event fd; they all go into one epoll set so the controller
// (and the daemon's loop) watches a single fd.
#include <gpiod.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>

#include "common/unique_fd.h"
#include "kiosk/gpio_backend.h"
#include "kiosk/poll_set.h"

namespace envmap::kiosk {
namespace {

// What exists, for the error message when the configured chip does not.
std::string present_chips() {
  std::string list;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("gpiochip", 0) == 0) list += (list.empty() ? "" : ", ") + name;
  }
  return list.empty() ? "no GPIO chip exists (no /dev/gpiochip*)" : "chips present: " + list;
}

class GpiodBackend : public GpioBackend {
 public:
  ~GpiodBackend() override {
    // Releasing the chip releases every line requested from it.
    if (chip_) gpiod_chip_close(chip_);
  }

  Status open_chip(const std::string& chip, const std::string& consumer) override {
    consumer_ = consumer;
    chip_ = gpiod_chip_open_lookup(chip.c_str());
    if (!chip_) {
      const int err = errno;
      return Error{"gpio chip \"" + chip + "\": cannot open (" + std::strerror(err) + "); " + present_chips()};
    }
    chip_name_ = gpiod_chip_name(chip_);
    Result<PollSet> poll = PollSet::create();
    if (!poll) return poll.error();
    poll_.emplace(std::move(poll.value()));
    return ok_status();
  }

  Status request_input(unsigned line, bool active_low) override {
    Result<gpiod_line*> l = line_of(line);
    if (!l) return l.error();
    if (gpiod_line_request_both_edges_events_flags(l.value(), consumer_.c_str(), flags(active_low)) != 0)
      return request_error(line, "input");
    const int fd = gpiod_line_event_get_fd(l.value());
    if (fd < 0) return request_error(line, "event fd of");
    // The tag is the index in lines_, not the offset: offsets can exceed the 32 tags of a PollSet.
    if (inputs_.size() >= 32) return Error{"gpio: at most 32 input lines"};
    if (Status st = poll_->add(fd, static_cast<uint32_t>(inputs_.size())); !st) return st;
    inputs_.push_back({line, l.value()});
    return ok_status();
  }

  Status request_output(unsigned line, bool active_low, bool initially_active) override {
    Result<gpiod_line*> l = line_of(line);
    if (!l) return l.error();
    if (gpiod_line_request_output_flags(l.value(), consumer_.c_str(), flags(active_low), initially_active ? 1 : 0) != 0)
      return request_error(line, "output");
    outputs_[line] = l.value();
    return ok_status();
  }

  Status set_output(unsigned line, bool active) override {
    auto it = outputs_.find(line);
    if (it == outputs_.end()) return Error{"gpio line " + std::to_string(line) + " is not a requested output"};
    if (gpiod_line_set_value(it->second, active ? 1 : 0) != 0)
      return Error{"gpio line " + std::to_string(line) + " on " + chip_name_ + ": cannot set: " + std::strerror(errno)};
    return ok_status();
  }

  int event_fd() const override { return inputs_.empty() ? -1 : poll_->fd(); }

  Result<std::vector<GpioEdge>> read_edges() override {
    std::vector<GpioEdge> edges;
    if (!poll_) return edges;
    Result<uint32_t> ready = poll_->ready_mask();
    if (!ready) return ready.error();
    for (size_t i = 0; i < inputs_.size(); ++i) {
      if (!(ready.value() & (1u << i))) continue;
      // Readable, so this read returns at once with what the kernel has queued (at least one).
      gpiod_line_event events[16];
      const int n = gpiod_line_event_read_multiple(inputs_[i].line, events, 16);
      if (n < 0)
        return Error{"gpio line " + std::to_string(inputs_[i].offset) + " on " + chip_name_ +
                     ": reading events: " + std::strerror(errno)};
      for (int k = 0; k < n; ++k) {
        const auto ts = std::chrono::seconds(events[k].ts.tv_sec) + std::chrono::nanoseconds(events[k].ts.tv_nsec);
        edges.push_back({inputs_[i].offset, events[k].event_type == GPIOD_LINE_EVENT_RISING_EDGE, ts});
      }
    }
    return edges;
  }

 private:
  struct Input {
    unsigned offset;
    gpiod_line* line;
  };

  static int flags(bool active_low) { return active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0; }

  Result<gpiod_line*> line_of(unsigned offset) {
    if (!chip_) return Error{"gpio: no chip open"};
    const unsigned n = gpiod_chip_num_lines(chip_);
    if (offset >= n)
      return Error{"gpio line " + std::to_string(offset) + " does not exist on " + chip_name_ + " (it has " +
                   std::to_string(n) + " lines, 0.." + std::to_string(n ? n - 1 : 0) + ")"};
    gpiod_line* line = gpiod_chip_get_line(chip_, offset);
    if (!line) return Error{"gpio line " + std::to_string(offset) + " on " + chip_name_ + ": " + std::strerror(errno)};
    return line;
  }

  Error request_error(unsigned offset, const char* what) const {
    const int err = errno;
    std::string msg = "gpio line " + std::to_string(offset) + " on " + chip_name_ + ": cannot request as " + what +
                      ": " + std::strerror(err);
    if (err == EBUSY) msg += " (another program holds it: see gpioinfo)";
    return Error{msg};
  }

  gpiod_chip* chip_ = nullptr;
  std::string chip_name_;
  std::string consumer_;
  std::optional<PollSet> poll_;
  std::vector<Input> inputs_;
  std::map<unsigned, gpiod_line*> outputs_;
};

}  // namespace

std::unique_ptr<GpioBackend> make_gpiod_backend() { return std::make_unique<GpiodBackend>(); }
bool built_with_gpiod() { return true; }

}  // namespace envmap::kiosk
