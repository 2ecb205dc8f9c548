#include "kiosk/fake_camera_source.h"

#include "kiosk/poll_set.h"

namespace envmap::kiosk {

FakeCameraSource::FakeCameraSource(Image frame) : frame_(std::move(frame)) {
  Result<UniqueFd> flag = make_event_flag();
  if (flag) ready_flag_ = std::move(flag.value());
}

Status FakeCameraSource::start() {
  if (!ready_flag_.valid()) return Error{"fake camera: no eventfd"};
  started_ = true;
  return ok_status();
}

Status FakeCameraSource::request_capture() {
  if (!started_) return Error{"fake camera: request_capture() before start()"};
  if (ready_) return ok_status();  // merged into the capture already waiting
  ++captures_;
  ready_ = frame_;
  signal_event_flag(ready_flag_.get());
  return ok_status();
}

std::optional<Image> FakeCameraSource::take_frame() {
  clear_event_flag(ready_flag_.get());
  return std::exchange(ready_, std::nullopt);
}

}  // namespace envmap::kiosk
