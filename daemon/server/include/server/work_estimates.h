// The memory a request will need, estimated from sizes known before any work (SPEC.md §10): what
// the daemon reserves from its budget (memory_budget.h) before it starts. Each estimate names what
// it assumes; where the work can grow past it (UV clipping), the work itself is bounded by a hard
// limit derived from the same numbers (UvLimits), so an estimate that is too small fails the
// request cleanly instead of growing the process.
#pragma once

#include <cstdint>
#include <optional>

#include "geometry/mesh.h"
#include "geometry/uv_generator.h"
#include "protocol/limits.h"
#include "protocol/messages.h"

namespace envmap::server {

// A frame message's header and fixed body: version 2 appends the environment generation (SPEC §5.7).
constexpr uint64_t frame_reply_overhead(uint32_t version) {
  return 24 + (version >= 2 ? protocol::kFrameFixedBodySizeV2 : protocol::kFrameFixedBodySize);
}

constexpr uint64_t pad8(uint64_t n) { return (n + 7) & ~uint64_t{7}; }

// SPEC.md §5.6: the whole frame message of a raw inline render (its tail padded to 8) on a
// connection of `version`.
inline uint64_t raw_inline_frame_bytes(uint32_t width, uint32_t height, uint32_t version) {
  return frame_reply_overhead(version) + pad8(uint64_t{width} * height * 4);
}

// A PNG of an RGBA8 image is at most a little larger than the pixels (stored deflate blocks, a filter
// byte per row, chunk headers): the bound zlib's deflateBound gives, rounded up.
inline uint64_t png_bound(uint32_t width, uint32_t height) {
  const uint64_t raw = uint64_t{height} * (uint64_t{width} * 4 + 1);
  return raw + raw / 1000 + 64 * 1024;
}

// The memfd a render's frame is delivered in (SPEC.md §6): the raw pixels with their huge-page
// padding (memfd.h), or the PNG's bound. What counts against max_memfd_bytes and the budget.
uint64_t memfd_frame_bytes(const protocol::Render& m);

// get_atlas (SPEC.md §5.17): the atlas reply for an image of `width` x `height` texels (the raw
// pixels, or a PNG within png_bound), and the work of making it: the image, the encoded PNG (moved,
// not copied, into a memfd or the reply) and the encoded reply frame.
inline uint64_t atlas_reply_bytes(uint64_t width, uint64_t height, protocol::ImageFormat format) {
  const uint64_t pixels = width * height * 4;
  const uint64_t encoded = format == protocol::ImageFormat::Png
                               ? png_bound(static_cast<uint32_t>(width), static_cast<uint32_t>(height))
                               : pixels;
  return 24 + protocol::kAtlasFixedBodySize + pad8(encoded);
}
inline uint64_t atlas_work_bytes(uint64_t width, uint64_t height, protocol::ImageFormat format) {
  const uint64_t png = format == protocol::ImageFormat::Png ? atlas_reply_bytes(width, height, format) : 0;
  return width * height * 4 + png + atlas_reply_bytes(width, height, format);
}
// The faces a get_atlas builds its level from (SPEC.md §5.17), for level-0 faces of `face_size`
// texels: their copy resampled to the atlas face size when the environment's differ, and the six
// box-filtered faces of every level 1..level (each a quarter of the one above; at most two are alive
// at once, all are counted).
inline uint64_t atlas_faces_work_bytes(uint64_t face_size, uint32_t level, bool resampled) {
  uint64_t bytes = resampled ? 6 * face_size * face_size * 4 : 0;
  for (uint32_t k = 1; k <= level && k < 32; ++k) {
    const uint64_t n = face_size >> k;
    bytes += 6 * n * n * 4;
  }
  return bytes;
}

// A UV buffer's memory, from the generator's own estimate (geometry's estimate_uv_buffer, which
// assumes a smooth, closed mesh and is within a factor of 2 above the real buffer on those): what is
// reserved is twice its buffer (vectors grow by doubling) and its scratch, plus the encoded reply.
struct UvWork {
  uint64_t reserve_bytes = 0;  // the buffer and the generator's scratch
  uint64_t reply_bytes = 0;    // the encoded uv_buffer reply
  UvLimits caps;               // the hard bound the generation runs under (no cancel token set)
};
// The caps are the protocol's limits and four times the estimate (and never below a small floor, so
// a tiny mesh that clips a lot still fits): a mesh that clips far more than a smooth one stops there
// rather than growing past what was reserved by more than that factor (and grows as below).
UvWork uv_work(const Mesh& mesh, const UvOptions& options, const protocol::Limits& limits);

// The caps are where the estimate stops, not where the budget does: a buffer that crosses them (a
// mesh of jagged normals, which the estimate does not model) is made again under four times the caps
// (at most the protocol's limits), its reservation grown in proportion from the budget, until it fits
// or the budget cannot hold the reservation (then limit_exceeded). No value when the caps are the
// protocol's limits already. Each step regenerates: at most a third more work than the last step.
std::optional<UvWork> grown_uv_work(const UvWork& work, const protocol::Limits& limits);
// The most one UV job may reserve as it grows: a quarter of the budget, the share of one peer's meshes.
inline uint64_t uv_growth_share(uint64_t budget_total) { return budget_total / 4; }

// What the current scene holds for a mirror of `mesh_bytes` and six faces of `face_size` texels:
// the CPU copies (the scene, the ray tracer's scene and its snapshot), the GL buffers and textures
// (host memory on llvmpipe: atlas with gutters, cube map, mip levels). Multiples measured by reading
// the code (gl_worker.cpp); a GPU keeps its textures elsewhere, so this errs on the safe side there.
// With --mipmaps the atlas's wider gutter and both chains take about 3 of the 6 face sets (faces of
// 256: the 864x576 atlas and its chain 1.69, the cube map's chain 1.33), without them about 2.4.
uint64_t scene_bytes(uint64_t mesh_bytes, uint64_t face_size);

// The mirror mesh a built-in object (select_scene) will have, from its parameters: vertices of
// 24 bytes (position, normal) and 12 bytes of indices per triangle.
uint64_t builtin_mesh_bytes(uint64_t triangles);

// The CPU ray tracer: the image, the hit mask and the mesh's BVH.
uint64_t trace_bytes(uint32_t width, uint32_t height, uint64_t triangles);

}  // namespace envmap::server
