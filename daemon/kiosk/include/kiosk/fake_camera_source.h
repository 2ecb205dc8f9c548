// FakeCameraSource: hands out images a test prepared, one per request_capture(), through a real
// eventfd, and counts requests so a test can prove a capture was (or was not) asked for.
#pragma once

#include <deque>

#include "common/unique_fd.h"
#include "kiosk/camera_source.h"

namespace envmap::kiosk {

class FakeCameraSource : public CameraSource {
 public:
  explicit FakeCameraSource(Image frame);  // every capture returns this image

  Status start() override;
  void stop() override { started_ = false; }
  int fd() const override { return ready_flag_.get(); }
  Status request_capture() override;
  std::optional<Image> take_frame() override;
  std::string description() const override { return "fake camera"; }

  void set_frame(Image frame) { frame_ = std::move(frame); }
  bool started() const { return started_; }
  size_t captures() const { return captures_; }

 private:
  Image frame_;
  UniqueFd ready_flag_;
  std::optional<Image> ready_;
  bool started_ = false;
  size_t captures_ = 0;
};

}  // namespace envmap::kiosk
