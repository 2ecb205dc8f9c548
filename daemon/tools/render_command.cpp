#include "render_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "geometry/image_metrics.h"
#include "geometry/raytracer.h"
#include "gl/render_mode.h"
#include "gl/renderer.h"
#include "gl/room_capture.h"

namespace envmap::tools {
namespace {

using gl::RenderMode;

std::string format_psnr(double db) {
  if (std::isinf(db)) return "inf";
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", db);
  return text;
}

}  // namespace

Status run_render_command(const RenderCommand& command, std::ostream& report) {
  Result<RenderMode> mode = gl::parse_mode(command.mode);
  if (!mode) return mode.error();
  if (command.box_projection && mode.value() != RenderMode::Raytrace && !gl::mode_supports_box_projection(mode.value()))
    return Error{"--box does not apply to mode " + command.mode};
  if (command.face_size < 1 || command.face_size > 4096) return Error{"face size must be in [1, 4096]"};
  if (Status s = validate_pose(command.pose); !s) return s;
  if (command.reference_samples < 1 || command.reference_samples > kMaxSamplesPerAxis)
    return Error{"reference samples must be in [1, " + std::to_string(kMaxSamplesPerAxis) + "]"};
  if (command.samples_per_axis < 1 || command.samples_per_axis > gl::kMaxFrameSamplesPerAxis)
    return Error{"samples per axis must be in [1, " + std::to_string(gl::kMaxFrameSamplesPerAxis) + "]"};

  // With a user environment the procedural walls are replaced at once: make the smallest.
  Scene scene = make_default_scene(command.environment ? 1 : command.face_size);
  if (command.environment) {
    Result<io::FaceImages> faces = io::load_environment(*command.environment);
    if (!faces) return faces.error();
    scene.walls = std::move(faces.value());
  }
  Image frame;
  std::string backend = "cpu";
  double frame_ms = 0.0;
  std::optional<ReferenceImage> reference, distant;
  if (command.compare || mode.value() == RenderMode::Raytrace || !command.reference_png.empty()) {
    Result<RayTracer> tracer = RayTracer::create(scene);
    if (!tracer) return tracer.error();
    TraceOptions trace;
    trace.samples_per_axis = command.reference_samples;
    const auto start = std::chrono::steady_clock::now();
    Result<ReferenceImage> ref = tracer->render(command.pose, trace);
    frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!ref) return ref.error();
    reference = std::move(ref.value());
    if (command.compare) {
      trace.distant_environment = true;
      Result<ReferenceImage> far = tracer->render(command.pose, trace);
      if (!far) return far.error();
      distant = std::move(far.value());
    }
  }
  if (mode.value() == RenderMode::Raytrace) {
    frame = reference->image;
  } else {
    gl::RendererOptions options;
    options.context.backend = command.backend;
    options.atlas_gutter = command.gutter;
    options.mipmaps = command.mipmaps;
    Result<std::unique_ptr<gl::Renderer>> renderer = gl::Renderer::create(options);
    if (!renderer) return renderer.error();
    backend = std::string(renderer.value()->context().backend_name());
    // The environment the paper's way: the room drawn into six faces from the capture centre with
    // FBOs (bit-exact with render_cube_faces for the default room; see room_capture_test).
    Result<gl::CubeFaces> faces = gl::capture_room_faces(renderer.value()->context(), scene, command.face_size);
    if (!faces) return faces.error();
    if (Status s = renderer.value()->set_environment({std::move(faces.value()), scene.room}); !s) return s;
    Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, command.sphere_triangles);
    if (!mirror) return mirror.error();
    if (Status s = renderer.value()->set_mirror(mirror->mesh, mirror->transform); !s) return s;
    gl::FrameOptions frame_options;
    frame_options.mode = mode.value();
    frame_options.box_projection = command.box_projection;
    frame_options.uv.max_direction_error = command.max_direction_error;
    frame_options.mipmapped = command.mipmaps;
    frame_options.samples_per_axis = command.samples_per_axis;
    const auto start = std::chrono::steady_clock::now();
    if (Status s = renderer.value()->render(command.pose, frame_options, frame); !s) return s;
    frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  if (!command.out_png.empty())
    if (Status s = write_png(command.out_png, frame); !s) return s;
  if (!command.reference_png.empty())
    if (Status s = write_png(command.reference_png, reference->image); !s) return s;

  report << "mode=" << command.mode << " box=" << (command.box_projection ? 1 : 0) << " size=" << command.pose.width
         << "x" << command.pose.height << " backend=" << backend;
  if (command.compare && reference && distant) {
    Result<ImageError> err = compare_to_reference(frame, reference->image, reference->mask);
    if (!err) return err.error();
    Result<ImageError> far = compare_to_reference(frame, distant->image, distant->mask);
    if (!far) return far.error();
    report << " psnr_db=" << format_psnr(err->psnr_db) << " max_abs=" << err->max_abs_error
           << " pixels=" << err->pixel_count << " psnr_distant_db=" << format_psnr(far->psnr_db)
           << " max_abs_distant=" << far->max_abs_error;
    Mask whole_frame(frame.width, frame.height);
    std::fill(whole_frame.bits.begin(), whole_frame.bits.end(), uint8_t{1});
    Result<ImageError> all = compare_images(frame, reference->image, whole_frame);
    if (!all) return all.error();
    report << " psnr_frame_db=" << format_psnr(all->psnr_db);
  }
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.2f", frame_ms);
  if (reference) report << " ref_samples=" << command.reference_samples;
  report << " samples=" << command.samples_per_axis;
  report << " frame_ms=" << ms << "\n";
  return ok_status();
}

}  // namespace envmap::tools
