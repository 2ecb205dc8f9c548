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

namespace {

Status validate(const RenderCommand& command, RenderMode mode) {
  if (command.box_projection && mode != RenderMode::Raytrace && !gl::mode_supports_box_projection(mode))
    return Error{"--box does not apply to mode " + command.mode};
  if (command.face_size < 1 || command.face_size > 4096) return Error{"face size must be in [1, 4096]"};
  if (Status s = validate_pose(command.pose); !s) return s;
  if (command.reference_samples < 1 || command.reference_samples > kMaxSamplesPerAxis)
    return Error{"reference samples must be in [1, " + std::to_string(kMaxSamplesPerAxis) + "]"};
  if (command.samples_per_axis < 1 || command.samples_per_axis > gl::kMaxFrameSamplesPerAxis)
    return Error{"samples per axis must be in [1, " + std::to_string(gl::kMaxFrameSamplesPerAxis) + "]"};
  return ok_status();
}

// The built-in room, its walls replaced by the user's environment when there is one.
Result<Scene> command_scene(const RenderCommand& command) {
  // With a user environment the procedural walls are replaced at once: make the smallest.
  Scene scene = make_default_scene(command.environment ? 1 : command.face_size);
  if (command.environment) {
    Result<io::FaceImages> faces = io::load_environment(*command.environment);
    if (!faces) return faces.error();
    scene.walls = std::move(faces.value());
  }
  return scene;
}

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The traced references: the real room always, the distant environment when comparing.
struct References {
  std::optional<ReferenceImage> room, distant;
  double room_ms = 0.0;  // the real room's trace: mode raytrace's frame time
};
Result<References> trace_references(const RenderCommand& command, const Scene& scene) {
  Result<RayTracer> tracer = RayTracer::create(scene);
  if (!tracer) return tracer.error();
  TraceOptions trace;
  trace.samples_per_axis = command.reference_samples;
  References out;
  const auto start = std::chrono::steady_clock::now();
  Result<ReferenceImage> room = tracer->render(command.pose, trace);
  out.room_ms = ms_since(start);
  if (!room) return room.error();
  out.room = std::move(room.value());
  if (command.compare) {
    trace.distant_environment = true;
    Result<ReferenceImage> far = tracer->render(command.pose, trace);
    if (!far) return far.error();
    out.distant = std::move(far.value());
  }
  return out;
}

// A GL mode's first frame into `frame`; its backend's name and the frame's time in `backend`, `ms`.
Status render_gl_frame(const RenderCommand& command, RenderMode mode, const Scene& scene, Image& frame,
                       std::string& backend, double& ms) {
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
  frame_options.mode = mode;
  frame_options.box_projection = command.box_projection;
  frame_options.uv.max_direction_error = command.max_direction_error;
  frame_options.mipmapped = command.mipmaps;
  frame_options.samples_per_axis = command.samples_per_axis;
  const auto start = std::chrono::steady_clock::now();
  if (Status s = renderer.value()->render(command.pose, frame_options, frame); !s) return s;
  ms = ms_since(start);
  return ok_status();
}

// The error keys of the report line: the mirror against both references, the whole frame against
// the real room.
Status report_errors(const Image& frame, const References& refs, std::ostream& report) {
  Result<ImageError> err = compare_to_reference(frame, refs.room->image, refs.room->mask);
  if (!err) return err.error();
  Result<ImageError> far = compare_to_reference(frame, refs.distant->image, refs.distant->mask);
  if (!far) return far.error();
  report << " psnr_db=" << format_psnr(err->psnr_db) << " max_abs=" << err->max_abs_error
         << " pixels=" << err->pixel_count << " psnr_distant_db=" << format_psnr(far->psnr_db)
         << " max_abs_distant=" << far->max_abs_error;
  Mask whole_frame(frame.width, frame.height);
  std::fill(whole_frame.bits.begin(), whole_frame.bits.end(), uint8_t{1});
  Result<ImageError> all = compare_images(frame, refs.room->image, whole_frame);
  if (!all) return all.error();
  report << " psnr_frame_db=" << format_psnr(all->psnr_db);
  return ok_status();
}

}  // namespace

Status run_render_command(const RenderCommand& command, std::ostream& report) {
  Result<RenderMode> mode = gl::parse_mode(command.mode);
  if (!mode) return mode.error();
  if (Status s = validate(command, mode.value()); !s) return s;
  Result<Scene> scene = command_scene(command);
  if (!scene) return scene.error();

  References refs;
  if (command.compare || mode.value() == RenderMode::Raytrace || !command.reference_png.empty()) {
    Result<References> traced = trace_references(command, scene.value());
    if (!traced) return traced.error();
    refs = std::move(traced.value());
  }
  Image frame;
  std::string backend = "cpu";
  double frame_ms = refs.room_ms;
  if (mode.value() == RenderMode::Raytrace) {
    frame = refs.room->image;
  } else if (Status s = render_gl_frame(command, mode.value(), scene.value(), frame, backend, frame_ms); !s) {
    return s;
  }
  if (!command.out_png.empty())
    if (Status s = write_png(command.out_png, frame); !s) return s;
  if (!command.reference_png.empty())
    if (Status s = write_png(command.reference_png, refs.room->image); !s) return s;

  report << "mode=" << command.mode << " box=" << (command.box_projection ? 1 : 0) << " size=" << command.pose.width
         << "x" << command.pose.height << " backend=" << backend;
  if (command.compare && refs.room && refs.distant)
    if (Status s = report_errors(frame, refs, report); !s) return s;
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.2f", frame_ms);
  if (refs.room) report << " ref_samples=" << command.reference_samples;
  report << " samples=" << command.samples_per_axis;
  report << " frame_ms=" << ms << "\n";
  return ok_status();
}

}  // namespace envmap::tools
