// Image files of either format the loaders accept, told apart by their signature bytes rather than
// by the file name (an upload has no name, and extensions lie).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "geometry/image.h"
#include "geometry/result.h"

namespace envmap::io {

enum class ImageFormat : uint8_t { Unknown, Png, Jpeg };

ImageFormat sniff_image_format(const uint8_t* data, size_t size);

// PNG (geometry/image.h, libpng) or JPEG (io/jpeg.h, libjpeg-turbo) to RGBA8. `what` names the source
// in errors: "pz.jpg: JPEG: Premature end of JPEG file", "sky.bin: neither a PNG nor a JPEG file".
Result<Image> decode_image(const uint8_t* data, size_t size, std::string_view what);

// read_file_bytes (size-capped) + decode_image; errors name the path.
Result<Image> read_image_file(const std::string& path);

}  // namespace envmap::io
