#include "io/face_images.h"

#include <cstddef>

#include "geometry/cube_face.h"

namespace envmap::io {
namespace {

std::string dims(const Image& img) { return std::to_string(img.width) + "x" + std::to_string(img.height); }

std::string label(CubeFace f, const std::string& source) {
  std::string s = std::string(face_name(f)) + " face";
  if (!source.empty()) s += " " + source;
  return s;
}

}  // namespace

Status check_face_images(const FaceImages& faces, const std::array<std::string, 6>& sources) {
  for (CubeFace f : kAllCubeFaces) {
    const size_t i = static_cast<size_t>(face_index(f));
    const Image& img = faces[i];
    const std::string who = label(f, sources[i]);
    if (img.width <= 0 || img.height <= 0) return Error{who + ": image is empty"};
    if (img.rgba.size() != static_cast<size_t>(img.width) * static_cast<size_t>(img.height) * 4)
      return Error{who + ": " + dims(img) + " image has the wrong byte count"};
    if (img.width != img.height) return Error{who + ": " + dims(img) + " is not square"};
    if (img.width > kMaxFaceSize)
      return Error{who + ": " + dims(img) + " exceeds the largest face, " + std::to_string(kMaxFaceSize) + " texels"};
    if (img.width != faces[0].width)
      return Error{who + ": " + dims(img) + ", but " + label(CubeFace::PosX, sources[0]) + " is " + dims(faces[0]) +
                   " (all six must be the same size)"};
  }
  return ok_status();
}

}  // namespace envmap::io
