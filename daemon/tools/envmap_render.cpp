// envmap-render: renders the built-in scene (scene.h) for a mode, pose and size to a PNG, prints its
// error against the two ray-traced references, the real room and the distant environment
// (tools::run_render_command), then a summary of the UV buffer the CPU generator makes for the same pose
// and mirror mesh, with its direction error at random points (direction_error.h).
//
// Exit codes: 0 success; 1 a runtime failure (no GL context, a file that cannot be written, an eye
// outside the room, ...); 2 bad usage (unknown option, a value out of range, options that do not go
// together). Results go to stdout, errors to stderr.
//
// Mode raytrace needs no GL: run_render_command traces it on the CPU and never creates a context.
// CLI11 2.1 inlines std::string moves that GCC 12's -Wnull-dereference misreads at -O2 (a false
// positive inside the library headers); the pragma covers only what is parsed here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <glm/vec3.hpp>

#include "common/log.h"
#include "common/result.h"
#include "geometry/atlas_layout.h"
#include "geometry/cube_face.h"
#include "geometry/direction_error.h"
#include "geometry/mesh_builtin.h"
#include "geometry/raytracer.h"
#include "geometry/reflection.h"
#include "geometry/scene.h"
#include "geometry/uv_buffer.h"
#include "geometry/uv_generator.h"
#include "gl/atlas_image.h"
#include "gl/context.h"
#include "gl/quality_preset.h"
#include "gl/render_mode.h"
#include "gl/renderer.h"
#include "io/environment_source.h"
#include "render_command.h"

namespace {

using namespace envmap;

constexpr int kExitRuntime = 1;
constexpr int kExitUsage = 2;
constexpr int kMaxFaceSize = 4096;  // run_render_command's limit (below AtlasLayout::kMaxFaceSize)

// ---- value parsing -------------------------------------------------------------------------------

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::optional<float> parse_float(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  float v = 0.0f;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int> parse_int(std::string_view s) {
  s = trim(s);
  int v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  return v;
}

// "x,y,z": three finite numbers.
std::optional<glm::vec3> parse_vec3(std::string_view s) {
  glm::vec3 v(0.0f);
  for (int i = 0; i < 3; ++i) {
    const size_t comma = s.find(',');
    if ((i < 2) != (comma != std::string_view::npos)) return std::nullopt;
    const std::optional<float> c = parse_float(i < 2 ? s.substr(0, comma) : s);
    if (!c) return std::nullopt;
    v[i] = *c;
    if (i < 2) s.remove_prefix(comma + 1);
  }
  return v;
}

// "N" (square) or "WxH", each in [1, kMaxImageDimension].
std::optional<std::array<int, 2>> parse_size(std::string_view s) {
  const size_t x = s.find_first_of("xX");
  const std::optional<int> w = parse_int(x == std::string_view::npos ? s : s.substr(0, x));
  const std::optional<int> h = x == std::string_view::npos ? w : parse_int(s.substr(x + 1));
  if (!w || !h || *w < 1 || *h < 1 || *w > kMaxImageDimension || *h > kMaxImageDimension) return std::nullopt;
  return std::array<int, 2>{*w, *h};
}

std::string format_vec3(glm::vec3 v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%g,%g,%g", static_cast<double>(v.x), static_cast<double>(v.y),
                static_cast<double>(v.z));
  return buf;
}

// ---- validators ------------------------------------------------------------------------------------

CLI::Validator vec3_validator() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        return parse_vec3(value) ? std::string() : "expected three finite numbers X,Y,Z, got '" + value + "'";
      },
      "");
}

CLI::Validator size_validator() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        return parse_size(value) ? std::string()
                                 : "expected N or WxH with each side in [1, " + std::to_string(kMaxImageDimension) +
                                       "], got '" + value + "'";
      },
      "");
}

CLI::Validator open_interval(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& value) -> std::string {
        const std::optional<float> v = parse_float(value);
        if (v && static_cast<double>(*v) > lo && static_cast<double>(*v) < hi) return {};
        std::ostringstream msg;
        msg << "expected a number in (" << lo << ", " << hi << "), got '" << value << "'";
        return msg.str();
      },
      "");
}

// ---- the UV buffer summary -------------------------------------------------------------------------

struct UvSummaryOptions {
  AtlasLayout layout;
  bool cull = false;
  bool box = false;
  size_t sphere_triangles = 4000;
  float max_direction_error = 0.0f;
};

// Random points per output triangle of the direction error (DirectionErrorPattern::Random).
constexpr int kDirectionErrorSamples = 64;

struct UvSummary {
  UvBuffer buffer;
  double generation_ms = 0.0;  // one generate() call, single-threaded
  std::optional<DirectionError> direction_error;
};

// The UV buffer of the scene's mirror, tessellated exactly as the GL modes tessellate it
// (gl::mirror_geometry), for the pose's eye.
Result<UvSummary> generate_uv_buffer(const Pose& pose, const UvSummaryOptions& options) {
  // The room and the mirror do not depend on the wall texture size: the smallest walls will do.
  const Scene scene = make_default_scene(1);
  Result<gl::MirrorGeometry> mirror = gl::mirror_geometry(scene.mirror, options.sphere_triangles);
  if (!mirror) return mirror.error();
  UvOptions uv;
  uv.layout = options.layout;
  uv.cull_backfaces = options.cull;
  uv.max_direction_error = options.max_direction_error;
  if (options.box) uv.box_projection = BoxProjection{scene.room.min, scene.room.max, scene.room.capture_centre};
  Result<MeshClusters> clusters = MeshClusters::build(mirror->mesh);  // once per mesh, as the daemon does
  if (!clusters) return Error{"mesh clusters: " + clusters.error().message};
  UvGenerator generator;
  UvSummary summary;
  const auto start = std::chrono::steady_clock::now();
  if (Status s =
          generator.generate(mirror->mesh, mirror->transform, pose.eye, uv, summary.buffer, {}, &clusters.value());
      !s)
    return Error{"UV generation: " + s.error().message};
  summary.generation_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  // The interpolation error of the buffer against its own surface (direction_error.h): what refinement
  // bounds. Random points, not the fixed ten of the benchmark, whose max misses the worst of a triangle.
  DirectionErrorOptions sampling;
  sampling.pattern = DirectionErrorPattern::Random;
  sampling.random_samples = kDirectionErrorSamples;
  if (Result<DirectionError> e = measure_direction_error(summary.buffer, pose.eye, uv.box_projection, sampling); e)
    summary.direction_error = e.value();
  return summary;
}

void print_uv_summary(std::ostream& out, const UvSummary& summary, const UvSummaryOptions& options) {
  const UvBuffer& buffer = summary.buffer;
  const UvStats& st = buffer.stats;
  out << "uv buffer: layout=" << arrangement_name(options.layout.arrangement)
      << " face_size=" << options.layout.face_size << " gutter=" << options.layout.gutter
      << " cull=" << (options.cull ? "on" : "off") << " box=" << (options.box ? "on" : "off")
      << " atlas=" << options.layout.width() << "x" << options.layout.height()
      << " max_direction_error=" << options.max_direction_error << "\n";

  std::vector<std::pair<std::string, uint64_t>> rows = {
      {"triangles in", st.triangles_in},
      {"culled", st.culled},
      {"single-face", st.single_face},
      {"clipped", st.clipped},
      {"subdivided", st.subdivided},
      {"depth-limited", st.depth_limited},
      {"refined", st.refined},
      {"triangles out", st.triangles_out},
      {"vertices out", static_cast<uint64_t>(buffer.vertices.size())},
  };
  for (CubeFace f : kAllCubeFaces)
    rows.emplace_back("face " + std::string(face_name(f)), st.triangles_per_face[static_cast<size_t>(face_index(f))]);

  size_t label_width = 0, value_width = 0;
  for (const auto& [label, value] : rows) {
    label_width = std::max(label_width, label.size());
    value_width = std::max(value_width, std::to_string(value).size());
  }
  for (const auto& [label, value] : rows) {
    const std::string v = std::to_string(value);
    out << "  " << label << std::string(label_width - label.size() + 2 + value_width - v.size(), ' ') << v << "\n";
  }
  // After the rows (which hold counts only): the generation time and the buffer's interpolation
  // error against its own surface (direction_error.h), the figure refinement bounds.
  char line[200];
  std::snprintf(line, sizeof line, "uv generation: %.2f ms", summary.generation_ms);
  out << line << "\n";
  if (summary.direction_error) {
    const DirectionErrorStats& a = summary.direction_error->affine;
    const DirectionErrorStats& p = summary.direction_error->projective;
    std::snprintf(
        line, sizeof line,
        "uv direction error (texels, %d random points per triangle, area-weighted): affine mean %.3f p99 %.3f "
        "max %.3f, projective mean %.3f p99 %.3f max %.3f",
        kDirectionErrorSamples, a.mean_texels, a.p99_texels, a.max_texels, p.mean_texels, p.p99_texels, p.max_texels);
    out << line << "\n";
  }
}

// ---- main ------------------------------------------------------------------------------------------

// Every option's value as the command line gave it (or its default), before the options that depend
// on one another are combined (finish_options).
struct Options {
  tools::RenderCommand command;  // its defaults are the tool's
  std::string mode = "raytrace";
  std::string size;  // "N" or "WxH"; empty: --width and --height
  int width = Pose{}.width, height = Pose{}.height;
  std::string eye = format_vec3(Pose{}.eye), target = format_vec3(Pose{}.target), up = format_vec3(Pose{}.up);
  float fov = Pose{}.vfov_deg;
  std::string layout_name = "3x2";
  bool cull = false;
  bool no_compare = false;
  std::string quality{gl::quality_preset_name(gl::kDefaultQualityPreset)};
  bool no_box = false;
  std::vector<std::string> env_faces;
  std::string env_image, env_layout = "auto", env_equirect;
  float env_exposure = 0.0f;
};

int usage_error(const std::string& message) {
  std::cerr << "envmap-render: " << message << "\nRun with --help for more information.\n";
  return kExitUsage;
}

// Every option, its check and its help, bound to `o`.
void declare_options(CLI::App& app, Options& o) {
  tools::RenderCommand& command = o.command;
  std::string &mode = o.mode, &size = o.size, &eye = o.eye, &target = o.target, &up = o.up;
  int &width = o.width, &height = o.height;
  float& fov = o.fov;
  std::string &layout_name = o.layout_name, &quality = o.quality;
  bool &cull = o.cull, &no_compare = o.no_compare, &no_box = o.no_box;
  std::vector<std::string>& env_faces = o.env_faces;
  std::string &env_image = o.env_image, &env_layout = o.env_layout, &env_equirect = o.env_equirect;
  float& env_exposure = o.env_exposure;

  std::vector<std::string> mode_names;
  for (gl::RenderMode m : gl::kAllRenderModes) mode_names.emplace_back(gl::mode_name(m));
  std::vector<std::string> backend_choices = {"auto"};
  for (std::string_view b : gl::backend_names()) backend_choices.emplace_back(b);
  const std::vector<std::string> layout_names = {"3x2", "6x1", "cross"};

  app.add_option("--mode", mode, "Render mode")->check(CLI::IsMember(mode_names));
  app.add_option("--backend", command.backend, "GL context backend (GL modes only)")
      ->check(CLI::IsMember(backend_choices));
  std::vector<std::string> preset_names;
  for (gl::QualityPreset p : gl::kQualityPresets) preset_names.emplace_back(gl::quality_preset_name(p));
  app.add_option("--quality", quality,
                 "Quality preset (gl/quality_preset.h): fast, balanced or reference; --samples,\n"
                 "--max-direction-error and --box/--no-box override its values")
      ->check(CLI::IsMember(preset_names));
  CLI::Option* box_opt =
      app.add_flag("--box", command.box_projection,
                   "Box projection (parallax correction) for the room: atlas, atlas-proj, cubemap-vertex,\n"
                   "cubemap-pixel; raytrace has real parallax anyway (default: the preset's)");
  app.add_flag("--no-box", no_box, "No box projection, whatever the preset")->excludes(box_opt);
  app.add_option("--samples", command.samples_per_axis,
                 "GL modes: N x N samples per pixel, resolved by their mean (default: the preset's)")
      ->type_name("N")
      ->check(CLI::Range(1, gl::kMaxFrameSamplesPerAxis));
  CLI::Option* size_opt = app.add_option("--size", size, "Image size, N (square) or WxH; sets --width and --height")
                              ->type_name("N|WxH")
                              ->check(size_validator());
  const auto dim_range = CLI::Range(1, kMaxImageDimension);
  app.add_option("--width", width, "Image width in pixels")->check(dim_range)->excludes(size_opt);
  app.add_option("--height", height, "Image height in pixels")->check(dim_range)->excludes(size_opt);
  app.add_option("--eye", eye, "Camera position (inside the room, outside the sphere)")
      ->type_name("X,Y,Z")
      ->check(vec3_validator());
  app.add_option("--target", target, "Point the camera looks at")->type_name("X,Y,Z")->check(vec3_validator());
  app.add_option("--up", up, "Camera up vector")->type_name("X,Y,Z")->check(vec3_validator());
  app.add_option("--fov", fov, "Vertical field of view, degrees, in (0, 180)")->check(open_interval(0.0, 180.0));
  app.add_option("--face-size", command.face_size, "Cube face (and wall texture) size in texels")
      ->check(CLI::Range(1, kMaxFaceSize));
  app.add_option("--gutter", command.gutter,
                 "Atlas gutter in texels, 1 to min(64, face size) (0 is refused: it gives a seam)")
      ->check(CLI::Range(0, AtlasLayout::kMaxGutter));
  app.add_flag("--mipmaps", command.mipmaps,
               "GL modes: mip chains (the atlas gutter widened to reach faces of 16 texels), trilinear sampling");
  app.add_option("--layout", layout_name, "Atlas arrangement of the UV summary (the GL atlas is 3x2)")
      ->check(CLI::IsMember(layout_names));
  CLI::Option* cull_opt = app.add_flag("--cull", cull, "Back-face culling in the UV summary (off: as the GL modes)");
  app.add_flag_callback(
         "--no-cull", [&cull] { cull = false; }, "No back-face culling in the UV summary (the default)")
      ->excludes(cull_opt);
  app.add_option("--max-direction-error", command.max_direction_error,
                 "Error-bounded refinement of the atlas modes' UV buffer: texels of the face, 0 = off")
      ->check(CLI::Range(0.0f, 1000.0f));
  app.add_option("--sphere-triangles", command.sphere_triangles, "Triangles of the mirror sphere's tessellation")
      ->check(CLI::Range(size_t{1}, static_cast<size_t>(kMaxBuiltinTriangles)));
  app.add_option("--out", command.out_png, "PNG of the rendered image (none if not given)")->type_name("PATH");
  app.add_option("--reference-out", command.reference_png, "PNG of the ray-traced reference (none if not given)")
      ->type_name("PATH");
  app.add_flag("--no-compare", no_compare, "Skip the references and their errors (GL modes)");
  app.add_option("--reference-samples", command.reference_samples,
                 "Rays per pixel along each axis of both references (real room, distant environment), N x N in\n"
                 "all; with mode raytrace the written image is this supersampled trace")
      ->type_name("N")
      ->check(CLI::Range(1, kMaxSamplesPerAxis));
  // The environment: the built-in room's walls unless one of these names image files.
  CLI::Option* faces_opt =
      app.add_option("--env-faces", env_faces,
                     "Six face images (PNG, JPEG, Radiance .hdr, OpenEXR .exr), +X -X +Y -Y +Z -Z, in GL orientation")
          ->expected(6)
          ->delimiter(',')
          ->type_name("F1,...,F6");
  CLI::Option* image_opt =
      app.add_option("--env-image", env_image, "One image holding the six faces in a layout (see --env-layout)")
          ->type_name("PATH")
          ->excludes(faces_opt);
  app.add_option(
         "--env-layout", env_layout,
         "Layout of --env-image: auto (from the aspect ratio), horizontal-cross, vertical-cross, strip-6x1, grid-3x2")
      ->needs(image_opt);
  app.add_option("--env-equirect", env_equirect, "An equirectangular (2:1) panorama, resampled to --face-size faces")
      ->type_name("PATH")
      ->excludes(faces_opt)
      ->excludes(image_opt);
  app.add_option("--env-exposure", env_exposure,
                 "Exposure in stops for HDR environment files (.hdr, .exr): each linear value times 2^stops, then the "
                 "fitted ACES curve and sRGB (io/tone_map.h); 8-bit files are not tone-mapped")
      ->check(CLI::Range(io::kMinExposureStops, io::kMaxExposureStops));
}

// The options that depend on one another, combined into o.command: the size, the pose, the quality
// preset's values for the knobs not set on their own, the environment. kExitUsage (said on stderr)
// or 0.
int finish_options(const CLI::App& app, Options& o) {
  tools::RenderCommand& command = o.command;
  std::string &mode = o.mode, &size = o.size, &eye = o.eye, &target = o.target, &up = o.up;
  int &width = o.width, &height = o.height;
  float& fov = o.fov;
  std::string& quality = o.quality;
  bool &no_compare = o.no_compare, &no_box = o.no_box;
  std::vector<std::string>& env_faces = o.env_faces;
  std::string &env_image = o.env_image, &env_layout = o.env_layout, &env_equirect = o.env_equirect;
  float& env_exposure = o.env_exposure;

  // Values the validators have accepted; now the options that depend on one another.
  command.mode = mode;
  command.compare = !no_compare;
  if (!size.empty()) {
    const std::array<int, 2> wh = *parse_size(size);
    width = wh[0];
    height = wh[1];
  }
  command.pose.eye = *parse_vec3(eye);
  command.pose.target = *parse_vec3(target);
  command.pose.up = *parse_vec3(up);
  command.pose.vfov_deg = fov;
  command.pose.width = width;
  command.pose.height = height;
  if (Status s = validate_pose(command.pose); !s) return usage_error("bad pose: " + s.error().message);

  const gl::RenderMode render_mode = gl::parse_mode(mode).value();
  if (command.box_projection && render_mode != gl::RenderMode::Raytrace &&
      !gl::mode_supports_box_projection(render_mode))
    return usage_error("--box does not apply to mode " + mode);
  // The preset's values for the knobs not set on their own. The scene is always the room the
  // environment is captured in, so a preset with box projection in rooms has it here; a mode
  // without box projection (spheremap) or the trace (real parallax) goes without.
  const gl::QualityKnobs knobs = gl::quality_knobs(gl::parse_quality_preset(quality).value());
  const bool gl_mode = render_mode != gl::RenderMode::Raytrace;
  if (app.count("--samples") == 0) command.samples_per_axis = gl_mode ? knobs.samples_per_axis : 1;
  if (app.count("--max-direction-error") == 0 && gl::mode_uses_uv_buffer(render_mode))
    command.max_direction_error = knobs.max_direction_error;
  if (app.count("--box") == 0 && !no_box)
    command.box_projection = knobs.box_projection_in_rooms && gl_mode && gl::mode_supports_box_projection(render_mode);

  if (!env_faces.empty()) {
    io::EnvironmentSource source;
    source.kind = io::EnvironmentKind::FaceFiles;
    std::copy(env_faces.begin(), env_faces.end(), source.face_paths.begin());
    command.environment = source;
  } else if (!env_image.empty()) {
    Result<io::CubeLayout> layout = io::parse_cube_layout(env_layout);
    if (!layout) return usage_error("--env-layout: " + layout.error().message);
    io::EnvironmentSource source;
    source.kind = io::EnvironmentKind::LayoutFile;
    source.path = env_image;
    source.layout = layout.value();
    command.environment = source;
  } else if (!env_equirect.empty()) {
    io::EnvironmentSource source;
    source.kind = io::EnvironmentKind::EquirectFile;
    source.path = env_equirect;
    source.face_size = command.face_size;
    command.environment = source;
  }
  if (command.environment)
    command.environment->tone.exposure_stops = env_exposure;
  else if (app.count("--env-exposure") > 0)
    return usage_error("--env-exposure needs --env-faces, --env-image or --env-equirect");
  return 0;
}

int run(int argc, char** argv) {
  Options o;
  CLI::App app{
      "Renders the built-in scene (a box room with six textured walls around a mirror sphere) for a mode, pose\n"
      "and size, prints its error against the ray-traced reference, and a summary of the UV buffer the CPU\n"
      "generator makes for the same pose. Mode raytrace needs no GL.\n"
      "Exit codes: 0 ok, 1 runtime failure, 2 bad usage.",
      "envmap-render"};
  app.set_version_flag("--version", "envmap-render " ENVMAPD_VERSION);
  app.option_defaults()->always_capture_default();
  app.failure_message([](const CLI::App* failed, const CLI::Error& e) {
    return "envmap-render: " + CLI::FailureMessage::simple(failed, e);  // the error, then "Run with --help"
  });
  app.get_formatter()->column_width(34);
  declare_options(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, or the error and a hint to stderr
    return code == 0 ? 0 : kExitUsage;
  }

  if (int bad = finish_options(app, o); bad != 0) return bad;
  tools::RenderCommand& command = o.command;

  UvSummaryOptions uv;
  uv.layout.face_size = command.face_size;
  uv.layout.gutter =
      command.mipmaps ? gl::mipmapped_gutter(command.face_size, command.gutter) : command.gutter;  // the GL atlas's
  uv.layout.arrangement = parse_arrangement(o.layout_name).value();
  uv.cull = o.cull;
  uv.box = command.box_projection;
  uv.sphere_triangles = command.sphere_triangles;
  uv.max_direction_error = command.max_direction_error;
  if (Status s = uv.layout.validate(); !s) return usage_error("bad atlas layout: " + s.error().message);

  // The render and its error (one line), then the UV summary.
  if (Status s = tools::run_render_command(command, std::cout); !s) {
    std::cerr << "envmap-render: " << s.error().message << "\n";
    return kExitRuntime;
  }
  if (!command.out_png.empty()) std::cout << "wrote " << command.out_png << "\n";
  if (!command.reference_png.empty()) std::cout << "wrote " << command.reference_png << " (reference)\n";

  Result<UvSummary> buffer = generate_uv_buffer(command.pose, uv);
  if (!buffer) {
    std::cerr << "envmap-render: " << buffer.error().message << "\n";
    return kExitRuntime;
  }
  print_uv_summary(std::cout, buffer.value(), uv);
  std::cout.flush();
  if (!std::cout) {
    std::cerr << "envmap-render: could not write to stdout\n";
    return kExitRuntime;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  envmap::set_log_program("envmap-render");
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "envmap-render: " << e.what() << "\n";
    return kExitRuntime;
  }
}
