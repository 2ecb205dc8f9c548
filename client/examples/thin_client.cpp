// A thin client: asks envmapd for the projective UV buffer of one eye position, builds the atlas of
// the built-in room locally (geometry + gl's CPU atlas builder, the same pixels the daemon uploads),
// draws the mirror with plain 2D texturing in fixed-function GL on OSMesa, and compares the picture
// with the daemon's own atlas-proj frame of the same pose over the mirror's pixels (PSNR).
//
//   envmapd_thin_client --socket /run/envmapd/envmapd.sock [--face-size 64] [--write-images DIR]
//   envmapd_thin_client --spawn path/to/envmapd            (starts its own daemon on a temp socket)
//
// Exit: 0 the images match (PSNR >= --min-psnr and max abs error <= --max-abs), 1 they do not, 2 bad
// arguments, 77 no daemon or no GL here (ctest counts that as skipped).
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/log.h"
#include "envmapd/client.h"
#include "fixed_function_draw.h"
#include "geometry/image_metrics.h"
#include "gl/atlas_image.h"
#include "test_support/child_process.h"

namespace {

namespace p = envmap::protocol;
constexpr int kSkip = 77;

struct Args {
  std::string socket;
  std::string spawn;   // an envmapd binary to start
  int face_size = 64;  // the room's face size: with --spawn the daemon is started with it
  int gutter = 2;      // envmapd's default atlas gutter
  int width = 160, height = 120;
  double min_psnr = 30.0;
  int max_abs = 255;  // the largest per-channel difference allowed over the mirror (255: unchecked)
  std::string write_images;
};

// envmapd on a temporary socket, stopped when this goes.
class SpawnedDaemon {
 public:
  bool start(const Args& args, std::string& socket) {
    char dir[] = "/tmp/envmapd-thin-XXXXXX";
    if (::mkdtemp(dir) == nullptr) return false;
    dir_ = dir;
    socket = dir_ + "/envmapd.sock";
    envmap::Result<envmap::ChildProcess> child = envmap::ChildProcess::spawn(
        {.argv = {args.spawn, "--socket", socket, "--backend", "egl-surfaceless", "--face-size",
                  std::to_string(args.face_size), "--sphere-triangles", "2000", "--log-level", "warning"}});
    if (!child) return false;
    process_ = std::move(child.value());
    return process_
        .wait_ready([&] { return envmapd::Client::connect(envmapd::Endpoint::unix_socket(socket)).ok(); },
                    std::chrono::seconds(30))
        .ok();
  }
  ~SpawnedDaemon() {
    process_.stop(SIGTERM, std::chrono::seconds(10));
    if (!dir_.empty()) ::rmdir(dir_.c_str());  // the daemon unlinks its socket
  }

 private:
  envmap::ChildProcess process_;
  std::string dir_;
};

bool parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return false;
    const char* v = argv[++i];
    if (k == "--socket")
      a.socket = v;
    else if (k == "--spawn")
      a.spawn = v;
    else if (k == "--face-size")
      a.face_size = std::atoi(v);
    else if (k == "--gutter")
      a.gutter = std::atoi(v);
    else if (k == "--width")
      a.width = std::atoi(v);
    else if (k == "--height")
      a.height = std::atoi(v);
    else if (k == "--min-psnr")
      a.min_psnr = std::atof(v);
    else if (k == "--max-abs")
      a.max_abs = std::atoi(v);
    else if (k == "--write-images")
      a.write_images = v;
    else
      return false;
  }
  return a.face_size > 0 && a.gutter >= 0 && a.width > 0 && a.height > 0 && a.max_abs >= 0;
}

// The mirror's pixels: drawn by us (alpha 255), less one pixel at the silhouette, where the two
// rasterisers may disagree about coverage.
envmap::Mask mirror_mask(const envmap::Image& drawn) {
  envmap::Mask mask(drawn.width, drawn.height);
  for (size_t i = 0; i < mask.bits.size(); ++i) mask.bits[i] = drawn.rgba[i * 4 + 3] == 255 ? 1 : 0;
  return envmap::erode_mask(mask);
}

}  // namespace

int main(int argc, char** argv) {
  envmap::set_log_program("envmapd_thin_client");
  Args args;
  if (!parse(argc, argv, args)) {
    std::fprintf(stderr,
                 "usage: envmapd_thin_client (--socket PATH | --spawn ENVMAPD) [--face-size N] [--gutter N]"
                 " [--width W] [--height H] [--min-psnr DB] [--max-abs N] [--write-images DIR]\n");
    return 2;
  }
  SpawnedDaemon spawned;
  if (!args.spawn.empty()) {
    if (::access(args.spawn.c_str(), X_OK) != 0 || !spawned.start(args, args.socket)) {
      std::fprintf(stderr, "thin_client: skipped: envmapd %s did not start (no GL?)\n", args.spawn.c_str());
      return kSkip;
    }
  }
  if (args.socket.empty()) args.socket = envmapd::default_socket_path();

  envmapd::Expected<envmapd::Client> client = envmapd::Client::connect(envmapd::Endpoint::unix_socket(args.socket));
  if (!client) {
    std::fprintf(stderr, "thin_client: skipped: %s\n", client.error().describe().c_str());
    return kSkip;
  }
  if (auto h = client->hello("thin_client"); !h) {
    std::fprintf(stderr, "thin_client: %s\n", h.error().describe().c_str());
    return 1;
  }

  envmap::Pose pose;  // the scene's documented default view
  pose.width = args.width;
  pose.height = args.height;
  const p::Vec3f eye{pose.eye.x, pose.eye.y, pose.eye.z};

  // 1. The UV buffer: projective coordinates into a 3x2 atlas with our face size and gutter.
  envmapd::Expected<p::UvBufferReply> uvs =
      client->get_uvs(p::GetUvs{.eye = eye,
                                .cull_backfaces = true,
                                .uv_kind = p::UvKind::Projective,
                                .atlas_layout = p::AtlasLayout::Grid3x2,
                                .face_size = static_cast<uint32_t>(args.face_size),
                                .gutter = static_cast<uint32_t>(args.gutter)});
  if (!uvs) {
    std::fprintf(stderr, "thin_client: %s\n", uvs.error().describe().c_str());
    return 1;
  }
  // 2. The atlas of the built-in room, built here on the CPU (no protocol message carries it).
  const envmap::Scene scene = envmap::make_default_scene(args.face_size);
  envmap::AtlasLayout layout;
  layout.face_size = args.face_size;
  layout.gutter = args.gutter;
  envmap::Image atlas;
  if (envmap::Status built =
          envmap::gl::build_atlas_image(envmap::render_cube_faces(scene, args.face_size), layout, atlas);
      !built) {
    std::fprintf(stderr, "thin_client: atlas: %s\n", built.error().message.c_str());
    return 1;
  }
  // 3. Our picture, with nothing but a 2D texture and glTexCoord4f.
  std::string why;
  std::unique_ptr<thin_client::FixedFunctionCanvas> canvas =
      thin_client::FixedFunctionCanvas::create(args.width, args.height, why);
  if (!canvas) {
    std::fprintf(stderr, "thin_client: skipped: no OSMesa: %s\n", why.c_str());
    return kSkip;
  }
  const envmap::Image ours = canvas->draw(uvs.value(), atlas, pose);
  // 4. The daemon's own atlas-proj frame of the same pose, at its quality (the same refinement and
  // projection as the UV buffer above) but one sample per pixel, as this client draws (protocol
  // version 4; an older daemon's frame has one sample per pixel anyway).
  const bool v4 = client->protocol_version() >= 4;
  envmapd::Expected<envmapd::Frame> frame =
      client->render(p::Render{.eye = eye,
                               .target = {pose.target.x, pose.target.y, pose.target.z},
                               .up = {pose.up.x, pose.up.y, pose.up.z},
                               .vertical_fov_deg = pose.vfov_deg,
                               .width = static_cast<uint32_t>(args.width),
                               .height = static_cast<uint32_t>(args.height),
                               .mode = p::RenderMode::AtlasProj,
                               .preset_quality = v4 ? std::optional<p::RenderPresetQuality>(
                                                          p::RenderPresetQuality{.samples_per_axis = 1})
                                                    : std::nullopt});
  if (!frame) {
    std::fprintf(stderr, "thin_client: %s\n", frame.error().describe().c_str());
    return 1;
  }
  envmap::Image theirs(args.width, args.height);
  std::copy(frame->image.bytes().begin(), frame->image.bytes().end(), theirs.rgba.begin());

  envmap::Result<envmap::ImageError> error = envmap::compare_images(ours, theirs, mirror_mask(ours));
  if (!error) {
    std::fprintf(stderr, "thin_client: compare: %s\n", error.error().message.c_str());
    return 1;
  }
  if (!args.write_images.empty()) {
    (void)envmap::write_png(args.write_images + "/thin_client.png", ours);
    (void)envmap::write_png(args.write_images + "/daemon_atlas_proj.png", theirs);
  }
  std::printf("thin client vs daemon atlas-proj: PSNR %.2f dB, max abs error %d, %zu mirror pixels, %zu triangles\n",
              error->psnr_db, error->max_abs_error, error->pixel_count, uvs->indices.size() / 3);
  return error->psnr_db >= args.min_psnr && error->max_abs_error <= args.max_abs ? 0 : 1;
}
