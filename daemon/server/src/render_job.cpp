// The render path: one job from the scheduler, rendered on the GL context, encoded, delivered inline
// or as a sealed memfd.
//
// A raw memfd frame is read back straight into the memfd it travels in: a writable memfd, prepared
// ahead of time by the render service's pool, is the readback's destination; sealing it ends every
// write (the daemon's mapping is gone first, see WritableMemfd::seal), then it is sent. The pixels
// are written once, by glReadPixels, into the pages the client maps.
#include <cmath>
#include <optional>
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

uint64_t ms_to_ns(double ms) { return ms > 0.0 ? static_cast<uint64_t>(std::llround(ms * 1e6)) : 0; }

// The protocol's split of a render that took `render_total_ns`, from the renderer's own timings.
// uv_ns is the CPU's texture coordinates: the UV buffer of the atlas modes (0 when it was reused) and
// the per-vertex reflections that cubemap-vertex looks the cube map up with. The sphere map's CPU
// rebuild is a texture, not coordinates: it stays in render_ns with the draw. render_ns is the rest
// of the render (scene upload, draw, glFinish), so the three add up to the render's whole time.
void split_render_time(uint64_t render_total_ns, gl::RenderMode mode, const gl::FrameTimings& t, protocol::FrameTiming& out) {
  const bool cpu_is_coordinates = mode == gl::RenderMode::Atlas || mode == gl::RenderMode::AtlasProj || mode == gl::RenderMode::CubemapVertex;
  out.uv_ns = cpu_is_coordinates ? ms_to_ns(t.cpu_ms) : 0;
  out.readback_ns = ms_to_ns(t.readback_ms);
  const uint64_t measured = out.uv_ns + out.readback_ns;
  out.render_ns = render_total_ns > measured ? render_total_ns - measured : 0;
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
  const Clock::time_point dequeued = Clock::now();
  gl::FrameOptions frame;
  frame.mode = to_gl(m.mode);
  frame.box_projection = m.box_projection;
  const Pose pose = pose_of(m);

  // Raw memfd frames render into their memfd. Taking it is part of the handover, like sealing and
  // sending it, so it falls between the queue and render timings and is reported in neither.
  std::optional<WritableMemfd> memfd;
  if (m.format == protocol::ImageFormat::RawRgba8 && m.delivery == protocol::Delivery::Memfd) {
    Result<WritableMemfd> taken = renderer_->take_frame_memfd(size_t{m.width} * m.height * 4);
    if (!taken) return send_error(s, job.request_id, ErrorCode::Internal, type, "memfd: " + taken.error().message);
    memfd.emplace(std::move(taken.value()));
  }

  const Clock::time_point start = Clock::now();
  const Status rendered_ok = memfd ? renderer_->render_into(scene_, pose, frame, memfd->bytes()) : renderer_->render(scene_, pose, frame, frame_);
  if (!rendered_ok) {
    log_warning(s.name + ": render failed: " + rendered_ok.error().message);
    return send_error(s, job.request_id, ErrorCode::Internal, type, "render: " + rendered_ok.error().message);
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
  reply.timing.queue_ns = ns_between(job.received, dequeued);
  split_render_time(ns_between(start, rendered), frame.mode, renderer_->last_timings(), reply.timing);

  if (memfd) {
    // The size was checked against max_frame_bytes when the request arrived (dispatch.cpp).
    reply.memfd_size = memfd->size();
    const Clock::time_point seal_start = Clock::now();
    Result<UniqueFd> sealed = memfd->seal();
    if (!sealed) return send_error(s, job.request_id, ErrorCode::Internal, type, sealed.error().message);
    const Clock::time_point sealed_at = Clock::now();
    send(s, reply, job.request_id, std::move(sealed.value()));
    // The memfd handover's own cost, for whoever tunes it (bench/README.md): sealing is dominated
    // by unmapping the daemon's writable mapping, which the kernel requires before F_SEAL_WRITE.
    if (log_level() == LogLevel::Debug)
      log_debug(s.name + ": memfd frame " + std::to_string(reply.memfd_size) + " bytes: seal " +
                std::to_string(ns_between(seal_start, sealed_at) / 1000) + " us, send " +
                std::to_string(ns_between(sealed_at, Clock::now()) / 1000) + " us");
    return;
  }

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

  if (m.delivery == protocol::Delivery::Memfd) {  // a PNG: its size is known only now, so it is written in
    Result<UniqueFd> fd = make_sealed_memfd("envmapd-frame", image);
    if (!fd) return send_error(s, job.request_id, ErrorCode::Internal, type, fd.error().message);
    reply.memfd_size = image.size();
    send(s, reply, job.request_id, std::move(fd.value()));
    return;
  }
  // Inline: lend the pixels to the reply for encoding and take them back, so the frame buffer keeps
  // its memory for the next render. Encoding copies them once, into the reply's (reused) buffer.
  reply.inline_data.swap(image);
  send(s, reply, job.request_id);
  reply.inline_data.swap(image);
}

}  // namespace envmap::server
