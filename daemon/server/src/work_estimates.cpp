#include "server/work_estimates.h"

#include <algorithm>

#include "server/memfd.h"

namespace envmap::server {

UvWork uv_work(const Mesh& mesh, const UvOptions& options, const protocol::Limits& limits) {
  const UvEstimate e = estimate_uv_buffer(mesh, options);
  UvWork w;
  w.reserve_bytes = 2 * uint64_t{e.output_bytes} + e.scratch_bytes;
  w.reply_bytes = e.output_bytes + 4096;
  constexpr uint64_t kFloor = 4096;
  w.caps.max_vertices =
      std::min<uint64_t>(limits.max_uv_vertices, std::max<uint64_t>(4 * uint64_t{e.vertices}, kFloor));
  w.caps.max_indices =
      std::min<uint64_t>(limits.max_uv_indices, std::max<uint64_t>(4 * uint64_t{e.indices}, 3 * kFloor));
  return w;
}

std::optional<UvWork> grown_uv_work(const UvWork& work, const protocol::Limits& limits) {
  UvWork g = work;
  g.caps.max_vertices = std::min<uint64_t>(limits.max_uv_vertices, 4 * uint64_t{work.caps.max_vertices});
  g.caps.max_indices = std::min<uint64_t>(limits.max_uv_indices, 4 * uint64_t{work.caps.max_indices});
  if (g.caps.max_vertices <= work.caps.max_vertices && g.caps.max_indices <= work.caps.max_indices) return std::nullopt;
  // The reservation grows with the larger of the two caps' factors.
  const double factor = std::max(
      static_cast<double>(g.caps.max_vertices) / static_cast<double>(std::max<size_t>(work.caps.max_vertices, 1)),
      static_cast<double>(g.caps.max_indices) / static_cast<double>(std::max<size_t>(work.caps.max_indices, 1)));
  g.reserve_bytes = static_cast<uint64_t>(static_cast<double>(work.reserve_bytes) * factor);
  g.reply_bytes = static_cast<uint64_t>(static_cast<double>(work.reply_bytes) * factor);
  return g;
}

uint64_t memfd_frame_bytes(const protocol::Render& m) {
  return m.format == protocol::ImageFormat::RawRgba8 ? frame_memfd_size(size_t{m.width} * m.height * 4)
                                                     : png_bound(m.width, m.height);
}

uint64_t scene_bytes(uint64_t mesh_bytes, uint64_t face_size) {
  const uint64_t faces = 6 * face_size * face_size * 4;
  // Mesh: the scene's copy, the renderer's, the ray tracer's scene and snapshot, the GL vertex and
  // index buffers, and the mesh clusters the scene and the renderer share (unit normals, half a
  // mesh's bytes, and a cluster per 4 to 64 triangles): about five copies.
  // Faces: the scene's faces and walls, the snapshot's walls, the atlas (gutters, mips: 4/3) and the
  // cube map: about six copies.
  return 5 * mesh_bytes + 6 * faces;
}

uint64_t builtin_mesh_bytes(uint64_t triangles) {
  // A closed built-in surface has about half as many vertices as triangles.
  return (triangles / 2 + 2) * 24 + triangles * 12;
}

uint64_t trace_bytes(uint32_t width, uint32_t height, uint64_t triangles) {
  const uint64_t pixels = uint64_t{width} * height;
  return pixels * (4 + 1) + triangles * 64;
}

}  // namespace envmap::server
