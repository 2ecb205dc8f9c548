// Image files of every format the loaders accept, told apart by their signature bytes rather than
// by the file name (an upload has no name, and extensions lie): PNG and JPEG as they are, Radiance
// HDR and OpenEXR tone-mapped to RGBA8 (io/hdr_image.h, io/tone_map.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "common/result.h"
#include "geometry/image.h"
#include "io/hdr_image.h"
#include "io/tone_map.h"

namespace envmap::io {

enum class ImageFormat : uint8_t { Unknown, Png, Jpeg, RadianceHdr, OpenExr };

ImageFormat sniff_image_format(const uint8_t* data, size_t size);
// "PNG", "JPEG", "Radiance HDR", "OpenEXR", "unknown".
std::string_view image_format_label(ImageFormat format);

struct DecodeOptions {
  ToneMapping tone{};                          // HDR files only; 8-bit files are taken as they are
  std::optional<ImageSize> expected{};         // HDR files: refused before decoding unless this size
  ImageFormat require = ImageFormat::Unknown;  // not Unknown: any other format is refused
};

// PNG (geometry/image.h, libpng), JPEG (io/jpeg.h, libjpeg-turbo), Radiance HDR or OpenEXR
// (io/hdr_image.h) to RGBA8. `what` names the source in errors: "pz.jpg: JPEG: Premature end of JPEG
// file", "sky.bin: not a PNG, JPEG, Radiance HDR or OpenEXR file".
Result<Image> decode_image(const uint8_t* data, size_t size, std::string_view what, const DecodeOptions& options = {});

// read_file_bytes (size-capped) + decode_image; errors name the path.
Result<Image> read_image_file(const std::string& path, const DecodeOptions& options = {});

}  // namespace envmap::io
