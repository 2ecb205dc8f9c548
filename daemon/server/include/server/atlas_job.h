// get_atlas's work (SPEC.md §5.17), on the GL thread: the atlas the atlas modes sample, as a reply.
//
// The atlas is built on the CPU by the very function the renderer's AtlasTexture uploads from
// (gl/atlas_image.h), from the scene's faces brought to the atlas face size as the renderer brings
// them (resample_bilinear), with the renderer's layout: so it is texel for texel the texture's level 0,
// with no GL readback (and it works without GL, backend none). A mip level k is built as the texture's
// mip chain builds it (build_atlas_mip_chain): the faces box-filtered k times, then the atlas of the
// level's layout with its own gutters; only the exact levels exist (a gutter of at least one texel),
// others are refused. Its memory is reserved before it is built (work_estimates.h: the filtered faces,
// the image, the encoded PNG and the reply); a memfd delivery's memory was reserved by the loop under
// the connection's memfd bound (SPEC.md §6.1) and travels with the reply.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "geometry/atlas_layout.h"
#include "gl/cube_faces.h"
#include "protocol/messages.h"
#include "server/job_outcome.h"
#include "server/memory_budget.h"
#include "server/render_service.h"

namespace envmap::server {

// The layout of the daemon's atlas for environment faces `face_width` texels wide: the renderer's
// (gl::atlas_layout_for): atlas_face_size when set, else the faces' own size; the gutter never wider
// than a face, and with --mipmaps widened for a seamless chain (gl::mipmapped_gutter).
AtlasLayout daemon_atlas_layout(const RenderServiceOptions& options, int face_width);

// Why `level` of the atlas `layout` cannot be delivered (it is not one of its exact mip levels), or
// nullopt when it can. Checked by the loop before a job is queued and by the job against the layout
// it builds (an upload may come between).
std::optional<std::string> atlas_level_refusal(const AtlasLayout& layout, uint32_t level);

struct AtlasJob {
  protocol::GetAtlas request;
  uint64_t request_id = 0;
  protocol::Limits limits;
  uint64_t environment_generation = 0;
  uint64_t memfd_sequence = 0;  // what a memfd atlas is named by (kAtlasSequenceBase + n)
};

// Builds, encodes and packs the atlas of `faces` in `layout`. `memfd` pays for a memfd delivery.
JobOutcome atlas_reply(const AtlasJob& job, const gl::CubeFaces& faces, const AtlasLayout& layout, Reservation memfd,
                       MemoryBudget& budget);

}  // namespace envmap::server
