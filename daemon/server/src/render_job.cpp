// The render path: one job from the scheduler, rendered on the GL context, encoded, delivered inline
// or as a sealed memfd.
#include <string>

#include "server/log.h"
#include "server/memfd.h"
#include "server/server.h"
#include "server_send.h"
#include "server/wire_convert.h"

namespace envmap::server {

using protocol::ErrorCode;
using Clock = std::chrono::steady_clock;

namespace {
uint64_t ns_between(Clock::time_point a, Clock::time_point b) {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count());
}
}  // namespace

bool Server::run_one_render() {
  // A client still holding unsent frames waits (its render stays pending and supersedable).
  auto next = scheduler_.pop_next([this](ClientId c) {
    Session* s = find(c);
    return s == nullptr || s->output.bytes_queued() <= config_.render_ready_bytes;
  });
  if (!next) return false;
  Session* s = find(next->first);
  if (s == nullptr) return true;  // gone meanwhile: nothing to answer
  render_job(*s, next->second);
  return true;
}

void Server::render_job(Session& s, RenderJob& job) {
  const uint16_t type = static_cast<uint16_t>(protocol::MessageType::Render);
  const protocol::Render& m = job.request;
  const Clock::time_point start = Clock::now();
  gl::FrameOptions frame;
  frame.mode = to_gl(m.mode);
  frame.box_projection = m.box_projection;
  if (Status st = renderer_->render(scene_, pose_of(m), frame, frame_); !st) {
    log_warning(s.name + ": render failed: " + st.error().message);
    return send_error(s, job.request_id, ErrorCode::Internal, type, "render: " + st.error().message);
  }
  const Clock::time_point rendered = Clock::now();
  ++stats_.frames_rendered;

  protocol::RenderedFrame reply;
  reply.width = m.width;
  reply.height = m.height;
  reply.mode = m.mode;
  reply.format = m.format;
  reply.delivery = m.delivery;
  reply.sequence = stats_.frames_rendered;
  reply.timing.queue_ns = ns_between(job.received, start);
  reply.timing.render_ns = ns_between(start, rendered);

  std::vector<uint8_t> png;
  if (m.format == protocol::ImageFormat::Png) {
    Result<std::vector<uint8_t>> encoded = encode_png(frame_);
    if (!encoded) return send_error(s, job.request_id, ErrorCode::Internal, type, "png: " + encoded.error().message);
    png = std::move(encoded.value());
    reply.timing.encode_ns = ns_between(rendered, Clock::now());
  }
  // Raw frames skip encoding: the pixels travel as read back.
  std::vector<uint8_t>& image = m.format == protocol::ImageFormat::Png ? png : frame_.rgba;
  if (uint64_t{image.size()} + 24 + 80 > config_.limits.max_frame_bytes)  // SPEC §5.6: a PNG checked once encoded
    return send_error(s, job.request_id, ErrorCode::LimitExceeded, type,
                      "the encoded frame (" + std::to_string(image.size()) + " bytes) exceeds max_frame_bytes");

  if (m.delivery == protocol::Delivery::Memfd) {
    Result<UniqueFd> fd = make_sealed_memfd("envmapd-frame", image);
    if (!fd) return send_error(s, job.request_id, ErrorCode::Internal, type, fd.error().message);
    reply.memfd_size = image.size();
    send(s, reply, job.request_id, std::move(fd.value()));
    return;
  }
  // Inline: lend the pixels to the reply for encoding and take them back, so the frame buffer keeps
  // its memory for the next render.
  reply.inline_data.swap(image);
  send(s, reply, job.request_id);
  reply.inline_data.swap(image);
}

}  // namespace envmap::server
