#include "io/environment_source.h"

#include <cstddef>

#include "geometry/cube_face.h"
#include "io/equirect.h"
#include "io/image_file.h"

namespace envmap::io {
namespace {

Result<FaceImages> load_face_files(const std::array<std::string, 6>& paths, const DecodeOptions& options) {
  FaceImages faces;
  for (CubeFace f : kAllCubeFaces) {
    const size_t i = static_cast<size_t>(face_index(f));
    if (paths[i].empty()) return Error{std::string(face_name(f)) + " face: no file given (six face files are needed)"};
    Result<Image> img = read_image_file(paths[i], options);
    if (!img) return img.error();
    faces[i] = std::move(img.value());
    // Check as each arrives, so a 16384^2 stray file fails before five more are decoded.
    if (!faces[0].empty() && (faces[i].width != faces[0].width || faces[i].width != faces[i].height)) break;
  }
  if (Status s = check_face_images(faces, paths); !s) return s.error();
  return faces;
}

Result<FaceImages> load_layout_file(const std::string& path, CubeLayout layout, const DecodeOptions& options) {
  Result<Image> img = read_image_file(path, options);
  if (!img) return img.error();
  Result<FaceImages> faces = faces_from_layout(img.value(), layout);
  if (!faces) return Error{path + ": " + faces.error().message};
  return faces;
}

Result<FaceImages> load_equirect_file(const std::string& path, int face_size, const DecodeOptions& options) {
  Result<Image> img = read_image_file(path, options);
  if (!img) return img.error();
  Result<FaceImages> faces =
      faces_from_equirect(img.value(), face_size > 0 ? face_size : equirect_face_size(img.value()));
  if (!faces) return Error{path + ": " + faces.error().message};
  return faces;
}

}  // namespace

Result<FaceImages> load_environment(const EnvironmentSource& source) {
  if (Status s = check_exposure(source.tone.exposure_stops, "environment"); !s) return s.error();
  const DecodeOptions options{.tone = source.tone};
  switch (source.kind) {
    case EnvironmentKind::FaceFiles: return load_face_files(source.face_paths, options);
    case EnvironmentKind::LayoutFile:
      if (source.path.empty()) return Error{"cube layout environment: no file given"};
      return load_layout_file(source.path, source.layout, options);
    case EnvironmentKind::EquirectFile:
      if (source.path.empty()) return Error{"equirectangular environment: no file given"};
      if (source.face_size < 0)
        return Error{source.path + ": face size " + std::to_string(source.face_size) + " is negative"};
      return load_equirect_file(source.path, source.face_size, options);
  }
  return Error{"unknown environment kind"};
}

}  // namespace envmap::io
