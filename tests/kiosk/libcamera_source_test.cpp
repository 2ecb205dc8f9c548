// The real libcamera backend on this machine (no camera here): --list-cameras says so, and a
// configured camera is a clear, prompt error, not a hang.
#include <gtest/gtest.h>

#include <chrono>

#include "device_nodes.h"
#include "kiosk/camera_face_feeder.h"
#include "kiosk/camera_source.h"

using namespace envmap::kiosk;

TEST(LibcameraSource, ListCameras) {
  auto cameras = list_cameras();
  if (!built_with_libcamera()) {
    ASSERT_FALSE(cameras.ok());
    EXPECT_NE(cameras.error().message.find("built without libcamera"), std::string::npos);
    return;
  }
  ASSERT_TRUE(cameras.ok()) << cameras.error().message;
  if (!kiosk_test::has_device_node("video")) {
    EXPECT_TRUE(cameras->empty());
    EXPECT_EQ(format_camera_list(cameras.value()), "no cameras found\n");
  }
}

TEST(LibcameraSource, NoCameraIsAPromptClearError) {
  if (kiosk_test::has_device_node("video")) GTEST_SKIP() << "this machine has video devices";
  CameraConfig config;
  auto source = make_libcamera_source(config);
  const auto t0 = std::chrono::steady_clock::now();
  envmap::Status st = source->start();
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  ASSERT_FALSE(st.ok());
  EXPECT_LT(elapsed, std::chrono::seconds(10));
  if (built_with_libcamera()) {
    EXPECT_NE(st.error().message.find("no camera found"), std::string::npos) << st.error().message;
  }
  // The feeder passes the source's error on.
  CameraFaceFeeder feeder(config, *source);
  EXPECT_FALSE(feeder.start().ok());
}

TEST(LibcameraSource, NamedCameraThatDoesNotExist) {
  if (kiosk_test::has_device_node("video")) GTEST_SKIP() << "this machine has video devices";
  CameraConfig config;
  config.id = "/base/soc/i2c0mux/i2c@1/imx477@1a";
  auto source = make_libcamera_source(config);
  envmap::Status st = source->start();
  ASSERT_FALSE(st.ok());
}
