// The libcamera source (Debian 12: libcamera 0.0.3, C++ API).
//
// One Request with one buffer is reused: request_capture() queues it, libcamera completes it on its
// own thread, the completion converts the buffer to RGBA8 under a mutex and raises an eventfd that
// the daemon's loop watches. Nothing blocks: no camera is an error from start() at once.
#include <sys/mman.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include <libcamera/libcamera.h>

#include "common/unique_fd.h"
#include "kiosk/camera_source.h"
#include "kiosk/pixel_convert.h"
#include "kiosk/poll_set.h"

namespace envmap::kiosk {
namespace {

namespace lc = libcamera;

// libcamera logs every pipeline handler probe at INFO to stderr; a daemon wants warnings only,
// unless the person running it asked for more through libcamera's own variable.
void quiet_libcamera_logs() {
  if (!std::getenv("LIBCAMERA_LOG_LEVELS")) lc::logSetLevel("*", "WARN");
}

// Formats the converter handles, in order of preference (no conversion work first).
struct FormatChoice {
  lc::PixelFormat format;
  PixelLayout layout;
};
const FormatChoice kFormats[] = {
    {lc::formats::ABGR8888, PixelLayout::ABGR8888}, {lc::formats::XBGR8888, PixelLayout::XBGR8888},
    {lc::formats::ARGB8888, PixelLayout::ARGB8888}, {lc::formats::XRGB8888, PixelLayout::XRGB8888},
    {lc::formats::BGR888, PixelLayout::BGR888},     {lc::formats::RGB888, PixelLayout::RGB888},
    {lc::formats::YUYV, PixelLayout::YUYV},         {lc::formats::NV12, PixelLayout::NV12},
};

std::string location_name(const lc::ControlList& props) {
  const auto loc = props.get(lc::properties::Location);
  if (!loc) return {};
  switch (*loc) {
    case lc::properties::CameraLocationFront: return "front";
    case lc::properties::CameraLocationBack: return "back";
    case lc::properties::CameraLocationExternal: return "external";
    default: return {};
  }
}

std::string no_camera_hint() {
  return "check `envmapd --list-cameras`, that the camera is connected, and that the service may open it "
         "(DeviceAllow=char-video4linux and char-media in envmapd.service)";
}

class LibcameraSource : public CameraSource {
 public:
  explicit LibcameraSource(CameraConfig config) : config_(std::move(config)) {}
  ~LibcameraSource() override { stop(); }

  Status start() override {
    Result<UniqueFd> flag = make_event_flag();
    if (!flag) return flag.error();
    ready_flag_ = std::move(flag.value());
    quiet_libcamera_logs();
    manager_ = std::make_unique<lc::CameraManager>();
    if (const int err = manager_->start(); err != 0) {
      manager_.reset();
      return Error{"camera: libcamera cannot start its camera manager: " + std::string(std::strerror(-err))};
    }
    const auto cameras = manager_->cameras();
    if (cameras.empty()) return fail("camera: no camera found (libcamera lists none); " + no_camera_hint());
    if (config_.id.empty()) {
      camera_ = cameras.front();
    } else {
      camera_ = manager_->get(config_.id);
      if (!camera_) {
        std::string ids;
        for (const auto& c : cameras) ids += (ids.empty() ? "" : ", ") + c->id();
        return fail("camera \"" + config_.id + "\": no such camera (present: " + ids + ")");
      }
    }
    if (camera_->acquire() != 0) {
      camera_.reset();
      return fail("camera " + id() + ": cannot acquire it (another program is using it)");
    }
    acquired_ = true;
    if (Status st = configure(); !st) return fail(st.error().message);
    camera_->requestCompleted.connect(this, &LibcameraSource::on_completed);
    if (const int err = camera_->start(); err != 0)
      return fail("camera " + id() + ": cannot start: " + std::strerror(-err));
    started_ = true;
    return ok_status();
  }

  void stop() override {
    if (started_) {
      camera_->stop();  // completes (cancels) the request in flight before returning
      started_ = false;
    }
    if (camera_) camera_->requestCompleted.disconnect(this);
    request_.reset();
    for (const Mapping& m : mappings_) munmap(m.address, m.length);
    mappings_.clear();
    allocator_.reset();
    configuration_.reset();
    if (acquired_) camera_->release();
    acquired_ = false;
    camera_.reset();
    if (manager_) manager_->stop();
    manager_.reset();
  }

  int fd() const override { return ready_flag_.get(); }

  Status request_capture() override {
    if (!started_) return Error{"camera: request_capture() before start()"};
    if (in_flight_.exchange(true)) return ok_status();  // merged into the capture in flight
    request_->reuse(lc::Request::ReuseBuffers);
    if (const int err = camera_->queueRequest(request_.get()); err != 0) {
      in_flight_ = false;
      return Error{"camera " + id() + ": cannot queue a capture: " + std::strerror(-err)};
    }
    return ok_status();
  }

  std::optional<Image> take_frame() override {
    clear_event_flag(ready_flag_.get());
    std::lock_guard lock(mutex_);
    return std::exchange(frame_, std::nullopt);
  }

  std::string description() const override { return description_; }

 private:
  struct Mapping {
    void* address;
    size_t length;
  };

  std::string id() const { return camera_ ? camera_->id() : config_.id; }

  Error fail(std::string message) {
    stop();
    return Error{std::move(message)};
  }

  Status configure() {
    configuration_ = camera_->generateConfiguration({lc::StreamRole::Viewfinder});
    if (!configuration_ || configuration_->empty()) return Error{"camera " + id() + ": offers no viewfinder stream"};
    lc::StreamConfiguration& sc = configuration_->at(0);
    sc.size = {config_.width, config_.height};
    sc.bufferCount = 1;
    // The first of our formats the camera keeps after validate() (which adjusts what it cannot do).
    bool found = false;
    for (const FormatChoice& choice : kFormats) {
      sc.pixelFormat = choice.format;
      if (configuration_->validate() != lc::CameraConfiguration::Invalid && sc.pixelFormat == choice.format) {
        layout_ = choice.layout;
        found = true;
        break;
      }
    }
    if (!found)
      return Error{"camera " + id() +
                   ": offers none of the formats envmapd converts (RGB/BGR 24/32-bit, YUYV, NV12); it offers " +
                   sc.pixelFormat.toString()};
    if (const int err = camera_->configure(configuration_.get()); err != 0)
      return Error{"camera " + id() + ": cannot configure: " + std::strerror(-err)};
    stream_ = sc.stream();
    width_ = static_cast<int>(sc.size.width);
    height_ = static_cast<int>(sc.size.height);
    stride_ = sc.stride;

    allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
    if (allocator_->allocate(stream_) < 0) return Error{"camera " + id() + ": cannot allocate frame buffers"};
    lc::FrameBuffer* buffer = allocator_->buffers(stream_).front().get();
    for (const lc::FrameBuffer::Plane& plane : buffer->planes()) {
      // Map from offset 0 (mmap offsets must be page-aligned; plane offsets need not be).
      const size_t length = plane.offset + plane.length;
      void* address = mmap(nullptr, length, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
      if (address == MAP_FAILED)
        return Error{"camera " + id() + ": cannot map a frame buffer: " + std::strerror(errno)};
      mappings_.push_back({address, length});
      planes_.push_back({static_cast<const uint8_t*>(address) + plane.offset, plane.length, 0});
    }
    // Plane 0 has the stream's stride; NV12's chroma plane has the same stride in bytes.
    for (Plane& p : planes_) p.stride = stride_;
    request_ = camera_->createRequest();
    if (!request_ || request_->addBuffer(stream_, buffer) != 0)
      return Error{"camera " + id() + ": cannot create a request"};
    description_ = "camera " + id() + ": " + std::to_string(width_) + "x" + std::to_string(height_) + " " +
                   std::string(layout_name(layout_));
    return ok_status();
  }

  // libcamera's thread.
  void on_completed(lc::Request* request) {
    if (request->status() == lc::Request::RequestComplete) {
      // A buffer smaller than its declared geometry (a driver bug) yields no frame, not a crash.
      Result<Image> image = convert_to_rgba(layout_, width_, height_, planes_.data(), planes_.size());
      std::lock_guard lock(mutex_);
      if (image) frame_ = std::move(image.value());
    }
    in_flight_ = false;
    signal_event_flag(ready_flag_.get());
  }

  CameraConfig config_;
  std::unique_ptr<lc::CameraManager> manager_;
  std::shared_ptr<lc::Camera> camera_;
  std::unique_ptr<lc::CameraConfiguration> configuration_;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  std::unique_ptr<lc::Request> request_;
  lc::Stream* stream_ = nullptr;
  std::vector<Mapping> mappings_;
  std::vector<Plane> planes_;
  PixelLayout layout_ = PixelLayout::XRGB8888;
  int width_ = 0, height_ = 0;
  unsigned stride_ = 0;
  bool acquired_ = false, started_ = false;
  std::atomic<bool> in_flight_{false};
  UniqueFd ready_flag_;
  std::mutex mutex_;
  std::optional<Image> frame_;
  std::string description_;
};

}  // namespace

Result<std::vector<CameraInfo>> list_cameras() {
  // envmapd --list-cameras prints a list for a person: libcamera's own lines (the pipeline probes,
  // "No IPA found", in colour) would bury it, so only its errors, uncoloured, unless the person
  // asked for more. libcamera reads these when its logger starts, which is here: the command runs
  // on one thread, so setenv is safe (the daemon's camera source uses logSetLevel instead).
  ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", /*overwrite=*/0);
  ::setenv("LIBCAMERA_LOG_NO_COLOR", "1", 0);
  lc::CameraManager manager;
  if (const int err = manager.start(); err != 0)
    return Error{"libcamera cannot start its camera manager: " + std::string(std::strerror(-err))};
  std::vector<CameraInfo> out;
  for (const auto& camera : manager.cameras()) {
    const auto& props = camera->properties();
    out.push_back({camera->id(), props.get(lc::properties::Model).value_or(""), location_name(props)});
  }
  manager.stop();
  return out;
}

std::unique_ptr<CameraSource> make_libcamera_source(const CameraConfig& config) {
  return std::make_unique<LibcameraSource>(config);
}

bool built_with_libcamera() { return true; }

}  // namespace envmap::kiosk
