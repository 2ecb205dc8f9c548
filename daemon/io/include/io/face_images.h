// The six faces of an environment as the loaders return them: indexed by face_index (+X -X +Y -Y +Z
// -Z), each in the cube_face.h image convention (column i is s, row 0 is t = 0, exactly what
// glTexImage2D uploads for that cube-map face).
#pragma once

#include <array>
#include <string>

#include "common/result.h"
#include "geometry/image.h"

namespace envmap::io {

using FaceImages = std::array<Image, 6>;

// The largest face any loader produces: the atlas's limit (AtlasLayout::kMaxFaceSize), so whatever
// loads also fits the renderer. Six 8192^2 RGBA8 faces are 1.5 GiB.
inline constexpr int kMaxFaceSize = 8192;

// All six non-empty, consistent, square and of one size, at most kMaxFaceSize. `sources` names each
// face's origin for the message ("px.png"); the error names the face and its source:
//   "-Y face ny.png: 256x255 is not square"
//   "+Z face pz.png: 128x128, but +X face px.png is 256x256 (all six must be the same size)"
Status check_face_images(const FaceImages& faces, const std::array<std::string, 6>& sources);

}  // namespace envmap::io
