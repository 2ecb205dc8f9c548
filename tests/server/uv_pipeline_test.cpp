// The two-stage frame path (work_queue.h) on its real parts, without sockets: UvWorker on a UV thread
// making each render's buffer while GlWorker on a GL thread draws the one before, as WorkQueue runs
// them. Every pipelined frame must equal the same pose rendered serially (the renderer making its
// own buffer), and a buffer made for a mirror that select_scene replaced between the stages must not
// be drawn. Each test runs with direct and with pixel-buffer readback; with the latter a frame's
// answer waits in readback until the next render's draw or the GL thread's idle work, and the
// answers must still come in order. Run under ThreadSanitizer too (scripts/dev, tsan-threads).
// Skips without GL.
#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "protocol/codec.h"
#include "protocol/frame_reader.h"
#include "server/gl_worker.h"
#include "server/job_thread.h"
#include "server/uv_worker.h"

namespace envmap::server {
namespace {

namespace p = protocol;

RenderTask task_at(float x, uint64_t id) {
  RenderTask t;
  t.request_id = id;
  t.request = p::Render{.eye = {x, 1.2f, 3.2f}, .target = {0, 0, 0}, .width = 96, .height = 72};
  t.request.mode = p::RenderMode::AtlasProj;
  t.received = std::chrono::steady_clock::now();
  return t;
}

// The pixels of an encoded inline raw frame (RenderTask::version is 1: the version 1 layout).
std::vector<uint8_t> pixels_of(const JobOutcome& o) {
  EXPECT_FALSE(o.error) << (o.error ? o.error->detail : "");
  p::FrameReader reader;
  reader.feed(o.reply);
  p::ReadStep step = reader.next();
  auto* frame = std::get_if<p::Frame>(&step);
  EXPECT_NE(frame, nullptr) << o.reply.size() << " bytes";
  if (!frame) return {};
  p::DecodeResult<p::Reply> reply = p::decode_reply(*frame, p::Limits{}, p::kMinProtocolVersion);
  EXPECT_TRUE(reply) << (reply ? "" : reply.error().detail);
  if (!reply) return {};
  auto* f = std::get_if<p::RenderedFrame>(&reply.value());
  EXPECT_NE(f, nullptr) << "reply index " << reply.value().index();
  return f ? f->inline_data : std::vector<uint8_t>{};
}

class UvPipeline : public ::testing::TestWithParam<gl::ReadbackMode> {
 protected:
  void SetUp() override {
    GlWorkerOptions o;
    o.render.backend = "egl-surfaceless";
    o.render.readback = GetParam();
    o.scene.face_size = 64;
    o.scene.sphere_triangles = 3000;
    std::string why;
    gl_thread_.run_and_wait([&] {
      Result<std::unique_ptr<GlWorker>> made = GlWorker::create(o, budget_);
      if (!made) {
        why = made.error().message;
        return;
      }
      gl_ = std::move(made.value());
      if (Status s = gl_->load_scene(std::nullopt); !s) why = s.error().message;
    });
    if (!gl_) GTEST_SKIP() << "no GL: " << why;
    ASSERT_TRUE(why.empty()) << why;
    ASSERT_EQ(gl_->deferred_readback(), GetParam() == gl::ReadbackMode::PixelBuffer);
    // As WorkQueue::start_gl: what is left in readback is read once the GL thread runs out of jobs.
    gl_thread_.set_idle_work([this] {
      if (gl_) gl_->finish_readbacks();
    });
    GlWorker* gl = gl_.get();
    uv_ = std::make_unique<UvWorker>(UvWorkerOptions{.cache_entries = 4, .limits = {}, .render = o.render}, budget_,
                                     UvSceneSource{.mirror = [gl] { return gl->mirror_snapshot(); },
                                                   .atlas_layout = [gl] { return gl->atlas_layout(); }});
  }
  void TearDown() override {
    uv_thread_.run_and_wait([] {});
    gl_thread_.run_and_wait([this] { gl_.reset(); });
  }

  // Renders on the GL thread (call it there); the answer lands in `out`, now or once read back, and
  // its request id is appended to answered_.
  void render_into(const RenderTask& task, std::optional<RenderUvs> uvs, std::vector<uint8_t>& out) {
    gl_->render(task, token_, Reservation{}, std::move(uvs), [this, id = task.request_id, &out](JobOutcome o) {
      out = pixels_of(o);
      answered_.push_back(id);
    });
  }
  // Answers so far, asked on the GL thread, where they are written.
  size_t answers() {
    size_t n = 0;
    gl_thread_.run_and_wait([&] { n = answered_.size(); });
    return n;
  }
  // Until `n` renders are answered: a deferred frame is read back by the GL thread's idle work, which
  // runs only once it has no job queued (so not between two run_and_wait calls posted back to back).
  void wait_for_answers(size_t n) {
    for (int i = 0; i < 5000 && answers() < n; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_EQ(answers(), n);
  }
  // The frame of `task` drawn on the GL thread with the renderer making its own buffer, read back.
  std::vector<uint8_t> serial_frame(const RenderTask& task) {
    std::vector<uint8_t> out;
    const size_t before = answers();
    gl_thread_.run_and_wait([&] { render_into(task, std::nullopt, out); });
    wait_for_answers(before + 1);
    return out;
  }

  MemoryBudget budget_{uint64_t{1} << 30};
  CancelToken token_;
  JobThread gl_thread_{"test-gl"};
  JobThread uv_thread_{"test-uv"};
  std::unique_ptr<GlWorker> gl_;
  std::unique_ptr<UvWorker> uv_;
  std::vector<uint64_t> answered_;  // request ids in the order answered (GL thread)
};

TEST_P(UvPipeline, PipelinedFramesEqualSerialOnes) {
  constexpr int kFrames = 8;
  std::vector<std::vector<uint8_t>> pipelined(kFrames);
  int left_in_readback = 0;  // GL thread
  // Each UV stage posts its draw to the GL thread, as WorkQueue::dispatch_render does, so render i's
  // draw overlaps render i+1's UV buffer.
  for (int i = 0; i < kFrames; ++i) {
    uv_thread_.post([this, i, &pipelined, &left_in_readback] {
      const RenderTask task = task_at(0.4f + 0.05f * static_cast<float>(i), static_cast<uint64_t>(i + 1));
      UvWorker::RenderUvsOrFailure made = uv_->render_uvs(task, token_);
      ASSERT_TRUE(made.uvs) << made.failure.error->detail;
      auto uvs = std::make_shared<std::optional<RenderUvs>>(std::move(made.uvs));
      gl_thread_.post([this, i, task, uvs, &pipelined, &left_in_readback] {
        render_into(task, std::move(*uvs), pipelined[static_cast<size_t>(i)]);
        if (gl_->frames_in_readback() > 0) ++left_in_readback;
      });
    });
  }
  uv_thread_.run_and_wait([] {});
  ASSERT_NO_FATAL_FAILURE(wait_for_answers(kFrames));
  EXPECT_EQ(uv_->generations(), static_cast<uint64_t>(kFrames));
  EXPECT_EQ(gl_->counters().uv_buffers_generated, 0u) << "the GL thread drew every buffer it was brought";
  std::vector<uint64_t> in_order(kFrames);
  for (int i = 0; i < kFrames; ++i) in_order[static_cast<size_t>(i)] = static_cast<uint64_t>(i + 1);
  EXPECT_EQ(answered_, in_order) << "answers in the order the renders came";
  size_t still_in_readback = 1;
  gl_thread_.run_and_wait([&] { still_in_readback = gl_->frames_in_readback(); });
  EXPECT_EQ(still_in_readback, 0u);
  if (GetParam() == gl::ReadbackMode::PixelBuffer) {
    EXPECT_EQ(left_in_readback, kFrames) << "each render job leaves its own frame in readback";
  }

  for (int i = 0; i < kFrames; ++i) {
    const std::vector<uint8_t> serial =
        serial_frame(task_at(0.4f + 0.05f * static_cast<float>(i), static_cast<uint64_t>(100 + i)));
    ASSERT_FALSE(serial.empty());
    EXPECT_EQ(pipelined[static_cast<size_t>(i)], serial) << "frame " << i;
  }
  // The last eye again: served from the one cache, nothing generated.
  UvWorker::RenderUvsOrFailure again;
  uv_thread_.run_and_wait([&] { again = uv_->render_uvs(task_at(0.4f + 0.05f * (kFrames - 1), 50), token_); });
  ASSERT_TRUE(again.uvs);
  EXPECT_EQ(again.uvs->generate_ms, 0.0);
  EXPECT_EQ(uv_->hits(), 1u);
}

TEST_P(UvPipeline, ABufferForAReplacedMirrorIsNotDrawn) {
  const RenderTask task = task_at(0.7f, 1);
  UvWorker::RenderUvsOrFailure made;
  uv_thread_.run_and_wait([&] { made = uv_->render_uvs(task, token_); });
  ASSERT_TRUE(made.uvs);
  // select_scene lands between the two stages: a coarser sphere.
  std::optional<p::MessageError> selected;
  gl_thread_.run_and_wait([&] {
    selected =
        gl_->select(p::SelectScene{.object = p::UvSphereParams{.rings = 8, .segments = 12, .radius = 1.0f}}, nullptr);
  });
  ASSERT_FALSE(selected) << selected->detail;
  std::vector<uint8_t> drawn;
  gl_thread_.run_and_wait([&] { render_into(task, std::move(made.uvs), drawn); });
  ASSERT_NO_FATAL_FAILURE(wait_for_answers(1));
  EXPECT_EQ(gl_->counters().uv_buffers_generated, 1u) << "the renderer made the new mirror's buffer itself";
  const std::vector<uint8_t> serial = serial_frame(task);
  ASSERT_FALSE(serial.empty());
  EXPECT_EQ(drawn, serial) << "the frame shows the mirror of its draw, not of its UV stage";
}

// A job that is not a render (here a select_scene) first reads back the frames left in readback, so
// that no frame waits behind it; the frame shows the mirror it was drawn with.
TEST_P(UvPipeline, ASceneChangeFinishesTheFramesInReadbackFirst) {
  const RenderTask task = task_at(0.5f, 1);
  const std::vector<uint8_t> expected = serial_frame(task_at(0.5f, 99));
  ASSERT_FALSE(expected.empty());
  std::vector<uint8_t> drawn;
  size_t before = 0, after = 0;
  std::optional<p::MessageError> selected;
  gl_thread_.run_and_wait([&] {
    const size_t answered = answered_.size();
    render_into(task, std::nullopt, drawn);
    before = answered_.size() - answered;
    selected =
        gl_->select(p::SelectScene{.object = p::UvSphereParams{.rings = 8, .segments = 12, .radius = 1.0f}}, nullptr);
    after = answered_.size() - answered;
  });
  ASSERT_FALSE(selected) << selected->detail;
  EXPECT_EQ(before, GetParam() == gl::ReadbackMode::PixelBuffer ? 0u : 1u) << "answered at once only when direct";
  EXPECT_EQ(after, 1u) << "answered before the scene changed";
  EXPECT_EQ(drawn, expected);
}

INSTANTIATE_TEST_SUITE_P(Readback, UvPipeline,
                         ::testing::Values(gl::ReadbackMode::Direct, gl::ReadbackMode::PixelBuffer),
                         [](const ::testing::TestParamInfo<gl::ReadbackMode>& mode) {
                           return mode.param == gl::ReadbackMode::Direct ? std::string("Direct")
                                                                         : std::string("PixelBuffer");
                         });

}  // namespace
}  // namespace envmap::server
