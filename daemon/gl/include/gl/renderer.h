// The GL renderer of the comparison: one context, the environment textures, the mirror's buffers and
// a program per mode, all created once; a frame updates buffers in place and reads back into the
// caller's Image. A context reset (robust contexts) is detected after each frame: the context and
// every GL object are rebuilt from the CPU copies kept here, and the frame is rendered again.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "geometry/atlas_layout.h"
#include "geometry/cube_face.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "geometry/mesh_clusters.h"
#include "geometry/scene.h"
#include "geometry/transform.h"
#include "geometry/uv_buffer.h"
#include "geometry/uv_generator.h"
#include "geometry/uv_provider.h"
#include "geometry/view_pyramid.h"
#include "gl/context.h"
#include "gl/cube_faces.h"
#include "gl/render_mode.h"

namespace envmap::gl {

// The environment: six faces captured at room.capture_centre inside the box room.{min, max}. The box
// is drawn as the background (the walls, as the cube map sees them) and is the box of box projection.
struct Environment {
  CubeFaces faces;
  Room room;
};

// How a frame's pixels come back from GL (RendererOptions::readback).
enum class ReadbackMode {
  // PixelBuffer where the context has it and is a GPU's; Direct on software rasterisers (llvmpipe,
  // softpipe, SwiftShader), where there is no copy to overlap and a pixel buffer only adds one.
  Auto,
  // glReadPixels into the destination after the draw: one copy, the thread waiting for the GPU.
  Direct,
  // glReadPixels into a pixel buffer with a fence (GLES 3, desktop GL 3.2): start_frame() returns
  // while the copy runs, finish_frame() maps it into the destination. A context without it fails
  // Renderer::create.
  PixelBuffer,
};
inline constexpr ReadbackMode kReadbackModes[] = {ReadbackMode::Auto, ReadbackMode::Direct, ReadbackMode::PixelBuffer};
std::string_view readback_mode_name(ReadbackMode mode);  // "auto", "direct", "pixel-buffer"
std::optional<ReadbackMode> parse_readback_mode(std::string_view name);

struct RendererOptions {
  ContextOptions context;
  // Texels; with mipmaps a minimum: the atlas gets mipmapped_gutter (atlas_image.h), wide enough for
  // a seamless chain down to faces of 16 texels (atlas_layout_for says which layout is built).
  int atlas_gutter = 2;
  // Texels per face of the atlas and the cube map; 0: the environment faces' own size. Faces of
  // another size are resampled (bilinear) when the environment is set.
  int atlas_face_size = 0;
  AtlasArrangement atlas_arrangement = AtlasArrangement::Grid3x2;
  // Builds the mip chains of the atlas (seamless at every level, atlas_image.h) and of the cube map,
  // so that frames may ask for trilinear sampling (FrameOptions::mipmapped). Off by default: the
  // reference takes one bilinear sample per pixel, and the chains and the wider gutter cost memory
  // (N = 256: atlas 780x520 -> 864x576 texels, and 4/3 of each texture for its chain).
  bool mipmaps = false;
  // Threads of the renderer's own UV generation (UvGenerator), for frames whose caller brings no
  // buffer: 0 = one per hardware thread. The buffer is the same for any count; meshes too small to
  // split run on the calling thread. No thread is started until such a frame needs one.
  unsigned uv_threads = 0;
  ReadbackMode readback = ReadbackMode::Direct;
};

// The atlas layout a renderer with these options builds for faces of `face_size` texels (after
// atlas_face_size): the UV buffers of its atlas modes are generated for this layout, and a thin
// client drawing its atlas needs UVs for the same one.
AtlasLayout atlas_layout_for(const RendererOptions& options, int face_size);

// The most samples per axis a frame may take (FrameOptions::samples_per_axis): 4 x 4 samples per pixel.
inline constexpr int kMaxFrameSamplesPerAxis = 4;

struct FrameOptions {
  RenderMode mode = RenderMode::AtlasProj;
  // Supersampling, against aliasing of the environment's detail in the mirror and of the
  // silhouette: N > 1 draws the frame N times larger in each axis into a second target and resolves
  // each pixel to the mean of its N x N samples, which lie where the ray tracer's supersampled
  // reference casts its rays (sub-pixel centres (i + 0.5) / N). 1 .. kMaxFrameSamplesPerAxis; the larger
  // target (N^2 times the frame's colour and depth) is kept for the next frame of that size
  // (target_bytes()).
  int samples_per_axis = 1;
  bool box_projection = false;  // for modes where mode_supports_box_projection
  // Trilinear sampling over the mip chains (the atlas's and the cube map's, the room's walls too)
  // instead of one bilinear sample from level 0; needs a renderer created with mipmaps (else
  // render() fails, ErrorKind::InvalidInput). Spheremap's own map, rebuilt per frame, has no chain.
  bool mipmapped = false;
  int sphere_map_size = 512;
  // UV generation (atlas modes). Its layout, box projection and view culling are set by the renderer.
  UvOptions uv;
  // View-frustum culling (atlas modes): triangles outside the view widened by frustum_margin_deg are
  // dropped before any reflection work. The image is the same either way (a culled triangle would
  // not have reached a pixel); the UV buffer stays reusable while the view turns by less than the
  // margin, and a thin client's buffer (get_uvs) is never culled.
  bool frustum_culling = true;
  float frustum_margin_deg = 10.0f;
  // Bounds on the frame's CPU work, for a caller that renders meshes it does not trust: the atlas
  // modes' UV generation (UvLimits as UvGenerator::generate takes them) and cubemap-vertex's
  // per-vertex reflections (max_vertices against the mirror's vertex count; the cancel token polled
  // every 4096 vertices). A limit or a cancel fails render() with its kind (LimitExceeded,
  // Cancelled). Not part of what a UV buffer is reused for: a buffer reused from an earlier frame
  // costs no work, whatever limits that frame had.
  UvLimits uv_limits{};
  // The atlas modes' UV buffer, made by the caller's UvProvider with frame_uv_request()'s options
  // for this pose and this renderer's mirror (the daemon makes it on its UV thread while the previous
  // frame draws). Null: the renderer makes it with its own provider. A buffer for another atlas
  // layout or box than the renderer's own (the environment changed size meanwhile) is not drawn: the
  // renderer makes the right one itself.
  const UvLease* uv_buffer = nullptr;
};

// The UV options and the view an atlas-mode frame of `pose` needs its buffer made with: frame.uv with
// the atlas `layout`, the room's box projection when the frame asks for it, and (with frustum
// culling) the view widened by the frame's margin to cull to, so that the buffer outlives small
// turns. What the renderer asks its own provider for, and what a caller bringing the buffer asks
// its provider for (UvRequest::options and ::view).
struct FrameUvOptions {
  UvOptions options;
  std::optional<ViewPyramid> view;
};
FrameUvOptions frame_uv_options(const Pose& pose, const FrameOptions& frame, const AtlasLayout& layout,
                                const Room& room);

// Where the last render() spent its time (steady clock, milliseconds), for the benchmark (bench/).
// cpu_ms: the per-frame CPU work of the mode: UV generation (atlas modes; 0 when the buffer was
// reused), per-vertex reflections (cubemap-vertex), the sphere map (spheremap). draw_ms: the rest of
// the GL work up to a glFinish (with pixel-buffer readback: the GL calls, the GPU's part then lands
// in readback_ms). readback_ms: glReadPixels, rows reversed while packing where the driver can
// (GL_ANGLE_pack_reverse_row_order, GL_MESA_pack_invert), else followed by a row swap; with
// pixel-buffer readback, starting it plus finish_frame's wait for the fence, map and copy.
struct FrameTimings {
  double cpu_ms = 0.0;
  double draw_ms = 0.0;
  double readback_ms = 0.0;
  bool uv_reused = false;
};

class Renderer {
 public:
  static Result<std::unique_ptr<Renderer>> create(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  Status set_environment(const Environment& environment);
  // A dynamic environment's refresh: the faces in `changed` replaced by those of `faces` (all six, as
  // set_environment takes them, resampled to atlas_face_size the same way), the room kept. Re-uploads
  // only the changed cube-map faces and, in the atlas, the changed faces' rectangles plus the gutter
  // texels sampled from them, at every mip level (environment_textures.h); the textures then hold
  // exactly what set_environment({faces, room}) would upload. Faces of another size than the
  // current ones (with atlas_face_size 0) change the atlas's size: that is a full set_environment.
  // Needs an environment; an empty mask does nothing.
  Status update_environment_faces(const CubeFaces& faces, FaceMask changed);
  // `clusters`, when given, were built from this mesh and are shared, not copied (the daemon's scene
  // keeps the one set both use); otherwise they are built here.
  Status set_mirror(const Mesh& mesh, const ObjectTransform& transform,
                    std::shared_ptr<const MeshClusters> clusters = nullptr);

  // Renders a GL mode (not Raytrace: that is the CPU's, raytracer.h) into `out`, RGBA8, row 0 top.
  // Needs an environment and a mirror.
  Status render(const Pose& pose, const FrameOptions& frame, Image& out);
  // The same frame into `rgba`, which must hold exactly pose.width * pose.height * 4 bytes (RGBA8,
  // row 0 top, no padding): glReadPixels writes straight into it, so a caller that delivers the
  // pixels from its own memory (the daemon's memfd frames) needs no Image and no copy.
  Status render_into(const Pose& pose, const FrameOptions& frame, std::span<uint8_t> rgba);

  // Frames whose readback overlaps what comes next (deferred_readback(): pixel-buffer readback).
  // start_frame draws the frame and starts its copy out of the framebuffer, and returns; the caller
  // then does other work on this thread (the daemon draws the next frame) and finish_frame waits for
  // the copy and writes the pixels into `rgba` as render_into does. Several frames may be in
  // readback at once, each holding a pixel buffer of its size until finished or dropped. A context
  // lost meanwhile loses the buffer: finish_frame then draws that frame again and reads it back
  // directly (its brought UV buffer is not kept: the renderer makes its own, with the same limits).
  struct FrameTicket {
    uint64_t id = 0;
  };
  bool deferred_readback() const { return deferred_readback_; }
  Result<FrameTicket> start_frame(const Pose& pose, const FrameOptions& frame);
  Status finish_frame(FrameTicket ticket, std::span<uint8_t> rgba);
  void drop_frame(FrameTicket ticket);
  size_t frames_in_readback() const { return started_.size(); }
  // The pixel buffers' storage (in readback or kept for the next frame), for a caller's budget.
  uint64_t readback_bytes() const;
  // The offscreen targets' storage (the frame's, and the supersampled one when a frame used it):
  // colour and depth, 8 bytes per texel, for a caller's budget.
  uint64_t target_bytes() const;
  uint64_t supersampled_target_bytes() const;
  // Gives the supersampled target's storage back (the next supersampled frame makes it again).
  void release_supersampled_target();

  const Context& context() const { return *context_; }
  // For one-off GL work on the renderer's context between frames (room_capture.h): every frame
  // sets all of the state it needs, so such work may leave bindings changed.
  Context& context() { return *context_; }
  const Environment& environment() const { return environment_; }
  // The UV buffer the last atlas-mode frame drew (statistics, the camera's used faces); empty after
  // a frame whose generation failed.
  const UvBuffer& uv_buffer() const;
  // Of the renderer's own provider (frames without a caller's buffer): frames whose UV buffer was
  // reused and buffers generated. Reflections depend on the eye position, the mirror and the UV
  // options, not on where the camera looks, so a pose that only turns the view (within the
  // frustum-culling margin) or a re-render of the same pose skips UV generation and its upload. Only
  // a generation that succeeded is reused: a failed one (a limit, a cancel) leaves nothing to reuse.
  uint64_t uv_reuses() const { return own_uvs_ ? own_uvs_->hits() : 0; }
  uint64_t uv_generations() const { return own_uvs_ ? own_uvs_->generations() : 0; }
  // The memory its own provider keeps (cache and scratch), for a caller's memory budget.
  uint64_t own_uv_bytes() const { return own_uvs_ ? own_uvs_->memory_bytes() + own_uvs_->scratch_bytes() : 0; }
  int context_rebuilds() const { return rebuilds_; }
  // Environment uploads: whole ones (set_environment, a context rebuild) and faces re-uploaded in all
  // (six per whole upload, the changed ones per update_environment_faces), so that a test or the
  // daemon's log can show a camera refreshing one face costs one face.
  uint64_t environment_full_uploads() const { return environment_full_uploads_; }
  uint64_t environment_face_uploads() const { return environment_face_uploads_; }
  const FrameTimings& last_timings() const { return timings_; }

  // Makes the next render() find its context lost, as a reset would: the rebuild path then runs on
  // any driver, robust or not.
  void simulate_context_loss_for_testing() { simulated_loss_ = true; }

 private:
  struct Gpu;
  explicit Renderer(const RendererOptions& options);
  Status build_gpu();  // every GL object, from the CPU copies
  void release_gpu();
  bool context_lost();
  Status rebuild_after_loss();
  // The checks every frame's pose and options pass before anything is drawn.
  Status check_frame(const Pose& pose, const FrameOptions& frame, size_t destination_bytes) const;
  // Runs `attempt` (a frame's GL work), rebuilding the context after a loss found before or after
  // it, at most twice: a reset between frames, then one during this frame.
  template <class Attempt>
  Status with_rebuilds(Attempt attempt);
  // The frame's passes into the offscreen target, without its readback.
  Status draw_frame(const Pose& pose, const FrameOptions& frame);
  // draw_frame, then a direct readback into `rgba`.
  Status draw_and_read(const Pose& pose, const FrameOptions& frame, std::span<uint8_t> rgba);
  // The frame's passes (mirror_passes.cpp): the room's walls, then the mirror in the frame's mode,
  // one function per mode.
  struct FrameSetup;
  void draw_background(const FrameSetup& f);
  Status draw_mirror(const FrameSetup& f);
  Status draw_atlas_mirror(const FrameSetup& f);
  Status draw_cube_vertex_mirror(const FrameSetup& f);
  void draw_cube_pixel_mirror(const FrameSetup& f);
  void draw_sphere_mirror(const FrameSetup& f);
  void draw_mesh_with(GLuint vbo, GLuint second_attribute);
  Status read_top_first(std::span<uint8_t> rgba);
  // With samples_per_axis N > 1: the frame's target to draw into (the N-times larger one), and the
  // resolve of its samples into the frame's own target afterwards.
  Status bind_supersampled_target(const Pose& pose, int n);
  void resolve_supersampled(int n);
  Status upload_mirror();
  // What the last mirror's frames grew (UV buffers, scratch, dynamic GL buffers), given back.
  void release_mirror_storage();
  // A new context and every GL object in it, from the CPU copies (a software driver's memory that
  // only the context's end gives back); not a loss, so context_rebuilds() does not count it.
  Status recreate_context();
  Status upload_environment();
  Status upload_environment_faces(FaceMask changed);

  RendererOptions options_;
  std::unique_ptr<Context> context_;
  std::unique_ptr<Gpu> gpu_;
  Environment environment_;
  bool has_environment_ = false;
  uint64_t environment_full_uploads_ = 0;
  uint64_t environment_face_uploads_ = 0;
  Mesh mesh_;
  // The mirror's clusters (geometry/mesh_clusters.h), the caller's when it has them (the daemon's
  // scene), else built here: UV generation skips whole clusters that face away or lie outside the view.
  std::shared_ptr<const MeshClusters> clusters_;
  ObjectTransform transform_;
  bool has_mirror_ = false;
  // The frame's UV buffer: the caller's when it brings a fitting one, else from own_uvs_ (made on
  // first need, one entry: the last buffer, reused while the eye stays).
  Result<UvLease> frame_uv_buffer(const Pose& pose, const FrameOptions& frame);
  std::optional<UvProvider> own_uvs_;
  UvLease drawn_uv_;                   // the last atlas-mode frame's buffer
  uint64_t mirror_version_ = 0;        // counts set_mirror calls: own_uvs_'s mirror id
  std::vector<float> vertex_scratch_;  // per-frame reflections, reused
  Image sphere_scratch_;
  int rebuilds_ = 0;
  bool simulated_loss_ = false;
  FrameTimings timings_;
  std::chrono::steady_clock::time_point timings_start_;  // the frame's draw began
  // Pixel-buffer readback: the mode resolved for this context, and the frames started and not yet
  // finished, with what a redraw after a context loss needs (rebuild: rebuilds_ when started).
  bool deferred_readback_ = false;
  struct StartedFrame {
    uint64_t id = 0;
    size_t slot = 0;
    int rebuild = 0;
    Pose pose;
    FrameOptions frame;
    FrameTimings timings;
  };
  std::vector<StartedFrame> started_;
  uint64_t last_ticket_ = 0;
};

// The mirror of a scene as a mesh in the world: a sphere is tessellated with about
// `sphere_triangles` triangles (make_uv_sphere_with_triangles) and placed by a transform.
struct MirrorGeometry {
  Mesh mesh;
  ObjectTransform transform;
};
Result<MirrorGeometry> mirror_geometry(const MirrorObject& mirror, size_t sphere_triangles);

}  // namespace envmap::gl
