// JPEG through libjpeg-turbo, to and from memory, as RGBA8 envmap::Images (alpha 255).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "geometry/image.h"

namespace envmap::io {

// Decodes a baseline or progressive JPEG (greyscale, YCbCr or RGB; CMYK is refused) to RGBA8.
// `what` names the source in errors ("pz.jpg", "uploaded face +Z"); errors carry libjpeg's message.
// The declared width and height are checked against [1, kMaxImageDimension] before any pixel memory
// is allocated. libjpeg reports truncated or corrupt data only as a warning and pads the picture with
// grey; here every warning is an error, since a face with a grey band is worse than a clear refusal.
Result<Image> decode_jpeg(const uint8_t* data, size_t size, std::string_view what = "JPEG data");

// Encodes RGBA8 (alpha dropped) at quality 1..100 (asserted). Tests and tools use it; the daemon may
// send frames this way where PNG is too large.
Result<std::vector<uint8_t>> encode_jpeg(const Image& image, int quality = 95);

}  // namespace envmap::io
