#include "server/atlas_job.h"

#include <algorithm>
#include <chrono>
#include <string>

#include "geometry/image.h"
#include "gl/atlas_image.h"
#include "gl/renderer.h"
#include "protocol/codec.h"
#include "server/memfd.h"
#include "server/wire_convert.h"
#include "server/work_estimates.h"

namespace envmap::server {

using protocol::ErrorCode;
using Clock = std::chrono::steady_clock;

AtlasLayout daemon_atlas_layout(const RenderServiceOptions& options, int face_width) {
  gl::RendererOptions renderer;
  renderer.atlas_gutter = options.atlas_gutter;
  renderer.atlas_arrangement = options.atlas_arrangement;
  renderer.mipmaps = options.mipmaps;
  return gl::atlas_layout_for(renderer, options.atlas_face_size > 0 ? options.atlas_face_size : face_width);
}

std::optional<std::string> atlas_level_refusal(const AtlasLayout& layout, uint32_t level) {
  const int levels = gl::exact_atlas_levels(layout);
  if (level < static_cast<uint32_t>(levels)) return std::nullopt;
  return "get_atlas: level " + std::to_string(level) + " is past the atlas's mip levels 0.." +
         std::to_string(levels - 1) + " (face size " + std::to_string(layout.face_size) + ", gutter " +
         std::to_string(layout.gutter) +
         "): a level needs the face size and gutter to halve exactly and the gutter to keep at least one texel";
}

JobOutcome atlas_reply(const AtlasJob& job, const gl::CubeFaces& faces, const AtlasLayout& layout, Reservation memfd,
                       MemoryBudget& budget) {
  const protocol::GetAtlas& m = job.request;
  const Clock::time_point start = Clock::now();
  if (Status v = layout.validate(); !v)
    return JobOutcome::failed(ErrorCode::NotReady, "get_atlas: " + v.error().message);
  if (std::optional<std::string> refused = atlas_level_refusal(layout, m.level))
    return JobOutcome::failed(ErrorCode::LimitExceeded, *refused);
  const int level = static_cast<int>(m.level);
  const AtlasLayout level_layout = gl::atlas_level_layout(layout, level);
  const bool resample = faces[0].width != layout.face_size;
  const uint64_t width = static_cast<uint64_t>(level_layout.width()),
                 height = static_cast<uint64_t>(level_layout.height());
  const uint64_t work = atlas_work_bytes(width, height, m.format) +
                        atlas_faces_work_bytes(static_cast<uint64_t>(layout.face_size), m.level, resample);
  Reservation work_memory = budget.try_reserve(MemoryUse::Work, work);
  if (work_memory.empty()) return JobOutcome::failed(ErrorCode::OverBudget, budget.refusal("this atlas", work));

  // The faces as the renderer holds them: resampled to the atlas face size when they differ.
  const gl::CubeFaces* source = &faces;
  gl::CubeFaces resampled;
  if (resample) {
    for (size_t f = 0; f < faces.size(); ++f)
      resampled[f] = resample_bilinear(faces[f], layout.face_size, layout.face_size);
    source = &resampled;
  }
  // Down the mip chain as build_atlas_mip_chain goes: each level's faces box-filtered from the level
  // above (two buffers, alternating).
  gl::CubeFaces filtered[2];
  for (int k = 1; k <= level; ++k) {
    gl::CubeFaces& next = filtered[k % 2];
    for (size_t f = 0; f < next.size(); ++f) gl::box_downsample((*source)[f], next[f]);
    source = &next;
  }
  Image atlas;
  if (Status s = gl::build_atlas_image(*source, level_layout, atlas); !s)
    return JobOutcome::failed(ErrorCode::Internal, "get_atlas: " + s.error().message);
  for (gl::CubeFaces& f : filtered) f = gl::CubeFaces{};
  resampled = gl::CubeFaces{};

  protocol::AtlasReply reply;
  reply.atlas_layout = to_wire(layout.arrangement);
  reply.face_size = static_cast<uint32_t>(layout.face_size);
  reply.gutter = static_cast<uint32_t>(layout.gutter);
  reply.level = m.level;
  reply.format = m.format;
  reply.delivery = m.delivery;
  reply.environment_generation = job.environment_generation;
  std::vector<uint8_t> bytes;
  if (m.format == protocol::ImageFormat::Png) {
    Result<std::vector<uint8_t>> png = encode_png(atlas);
    if (!png) return JobOutcome::failed(ErrorCode::Internal, "get_atlas: png: " + png.error().message);
    bytes = std::move(png.value());
  } else {
    bytes = std::move(atlas.rgba);
  }
  atlas = Image{};
  reply.encode_ns =
      static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count());
  const uint64_t frame_bytes =
      24 + protocol::kAtlasFixedBodySize + (m.delivery == protocol::Delivery::Inline ? pad8(bytes.size()) : 0);
  if (frame_bytes > job.limits.max_frame_bytes || bytes.size() > job.limits.max_frame_bytes)
    return JobOutcome::failed(ErrorCode::LimitExceeded,
                              "the atlas (" + std::to_string(bytes.size()) +
                                  " bytes) exceeds max_frame_bytes = " + std::to_string(job.limits.max_frame_bytes) +
                                  (m.delivery == protocol::Delivery::Inline ? "; ask for png or memfd" : ""));
  JobOutcome o;
  if (m.delivery == protocol::Delivery::Memfd) {
    Result<UniqueFd> fd = make_sealed_memfd("envmapd-atlas", bytes);
    if (!fd) return JobOutcome::failed(ErrorCode::Internal, "get_atlas: " + fd.error().message);
    reply.memfd_size = bytes.size();
    reply.sequence = job.memfd_sequence;
    memfd.resize_anyway(bytes.size());  // it was reserved for the bound
    o.fd = std::move(fd.value());
    o.memfd_memory = std::move(memfd);
    o.frame_sequence = reply.sequence;  // release_frame names it so (SPEC.md §6.1)
  } else {
    reply.inline_data = std::move(bytes);
  }
  protocol::encode_append(reply, job.request_id, o.reply);
  o.reply_memory = budget.reserve_anyway(MemoryUse::Output, o.reply.size());
  return o;
}

}  // namespace envmap::server
