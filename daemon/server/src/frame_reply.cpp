#include "server/frame_reply.h"

#include <chrono>
#include <string>

#include "protocol/codec.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using Clock = std::chrono::steady_clock;

namespace {

protocol::RenderedFrame frame_fields(const FrameReplyInput& in) {
  const protocol::Render& m = in.task.request;
  protocol::RenderedFrame reply;
  reply.width = m.width;
  reply.height = m.height;
  reply.mode = m.mode;
  reply.format = m.format;
  reply.delivery = m.delivery;
  reply.sequence = in.sequence;
  reply.timing = in.timing;
  if (in.task.version >= 2) reply.environment_generation = in.environment_generation;  // v2's layout
  return reply;
}

JobOutcome encoded(const protocol::RenderedFrame& reply, uint64_t request_id, UniqueFd fd, Reservation memfd_memory,
                   MemoryBudget& budget) {
  JobOutcome o;
  protocol::encode_append(reply, request_id, o.reply);
  o.reply_memory = budget.reserve_anyway(MemoryUse::Output, o.reply.size());
  o.fd = std::move(fd);
  o.memfd_memory = std::move(memfd_memory);
  o.frame_sequence = reply.sequence;
  return o;
}

}  // namespace

JobOutcome frame_reply_from_memfd(const FrameReplyInput& in, WritableMemfd memfd, Reservation memfd_memory,
                                  MemoryBudget& budget) {
  protocol::RenderedFrame reply = frame_fields(in);
  // The size was checked against max_frame_bytes when the request arrived (request admission).
  reply.memfd_size = memfd.size();
  Result<UniqueFd> sealed = memfd.seal();
  if (!sealed) return JobOutcome::failed(ErrorCode::Internal, "memfd: " + sealed.error().message);
  return encoded(reply, in.task.request_id, std::move(sealed.value()), std::move(memfd_memory), budget);
}

JobOutcome frame_reply_from_image(const FrameReplyInput& in, Image& image, Reservation memfd_memory,
                                  MemoryBudget& budget) {
  const protocol::Render& m = in.task.request;
  protocol::RenderedFrame reply = frame_fields(in);
  std::vector<uint8_t> png;
  if (m.format == protocol::ImageFormat::Png) {
    const Clock::time_point start = Clock::now();
    Result<std::vector<uint8_t>> encoded_png = encode_png(image);
    if (!encoded_png) return JobOutcome::failed(ErrorCode::Internal, "png: " + encoded_png.error().message);
    png = std::move(encoded_png.value());
    reply.timing.encode_ns =
        static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count());
  }
  // Raw frames skip encoding: the pixels travel as read back.
  std::vector<uint8_t>& bytes = m.format == protocol::ImageFormat::Png ? png : image.rgba;
  const uint64_t frame_bytes =
      frame_reply_overhead(in.task.version) + (m.delivery == protocol::Delivery::Inline ? pad8(bytes.size()) : 0);
  if (frame_bytes > in.task.limits.max_frame_bytes || bytes.size() > in.task.limits.max_frame_bytes)
    return JobOutcome::failed(ErrorCode::LimitExceeded, "the encoded frame (" + std::to_string(bytes.size()) +
                                                            " bytes) exceeds max_frame_bytes = " +
                                                            std::to_string(in.task.limits.max_frame_bytes));
  if (m.delivery == protocol::Delivery::Memfd) {  // a PNG (a raw memfd frame was read back into its memfd)
    Result<UniqueFd> fd = make_sealed_memfd("envmapd-frame", bytes);
    if (!fd) return JobOutcome::failed(ErrorCode::Internal, fd.error().message);
    reply.memfd_size = bytes.size();
    memfd_memory.resize_anyway(bytes.size());  // it was reserved for the PNG's bound
    return encoded(reply, in.task.request_id, std::move(fd.value()), std::move(memfd_memory), budget);
  }
  // Inline: lend the pixels to the reply for encoding and take them back, so the image keeps its
  // memory for the next render. Encoding copies them once, into the reply's bytes.
  reply.inline_data.swap(bytes);
  JobOutcome o = encoded(reply, in.task.request_id, UniqueFd{}, std::move(memfd_memory), budget);
  reply.inline_data.swap(bytes);
  return o;
}

}  // namespace envmap::server
