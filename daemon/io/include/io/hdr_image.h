// High-dynamic-range image files, decoded from memory and tone-mapped (io/tone_map.h) to the RGBA8
// images every loader returns, so a .hdr or .exr panorama, cross or face set goes wherever a PNG
// goes. Radiance RGBE (.hdr, "#?RADIANCE" / "#?RGBE") through stb_image (Debian's libstb-dev, the
// shared libstb): the reader most tools use for .hdr, from memory, with the header's size readable
// before any pixel is decoded. OpenEXR (.exr) through the OpenEXR 3.1 library (libopenexr-dev),
// the reference implementation, fuzzed upstream: scanline and tiled files, any compression, the RGBA
// or luminance/chroma channels of the first part.
//
// Both check the file's width and height against [1, kMaxImageDimension] (and against `expected`,
// when the caller knows the size, as the daemon does from an upload's descriptor) before a pixel is
// decoded; a Radiance file's scanlines are also checked complete and well formed before stb sees them
// (radiance.cpp says why). Errors name `what` and say why: "sky.hdr: Radiance HDR: truncated (the
// file's 3000 bytes end in row 7 of 512)", "sun.exr: OpenEXR: no R, G, B or Y channel (...)". A
// decode holds at most hdr_decode_peak_bytes at once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "geometry/image.h"
#include "io/tone_map.h"

namespace envmap::io {

struct ImageSize {
  int width = 0;
  int height = 0;
  friend bool operator==(const ImageSize&, const ImageSize&) = default;
};

// The signatures, as sniff_image_format (io/image_file.h) tests them.
bool is_radiance_hdr(const uint8_t* data, size_t size);
bool is_openexr(const uint8_t* data, size_t size);

// The most memory a decode of a width x height file holds at once: the float image before tone
// mapping (16 bytes per texel: RGBA float; OpenEXR's half RGBA needs 8, Radiance's float 16) plus
// the RGBA8 result (4 bytes per texel).
inline uint64_t hdr_decode_peak_bytes(uint64_t width, uint64_t height) { return width * height * (16 + 4); }

// The width and height from the file's header alone, nothing decoded (envmapctl fills an upload's
// image descriptor with them). Errors as the decoders'.
Result<ImageSize> radiance_size(const uint8_t* data, size_t size, std::string_view what);
Result<ImageSize> openexr_size(const uint8_t* data, size_t size, std::string_view what);

Result<Image> decode_radiance(const uint8_t* data, size_t size, std::string_view what, const ToneMapping& tone,
                              std::optional<ImageSize> expected = std::nullopt);
Result<Image> decode_openexr(const uint8_t* data, size_t size, std::string_view what, const ToneMapping& tone,
                             std::optional<ImageSize> expected = std::nullopt);

// For tests and tools that make HDR files (the sample sky of envmap-make-sky): RGB float rows top
// to bottom, 3 floats per texel, to a Radiance file (run-length encoded, through stb_image_write) or
// an OpenEXR file (half RGB, ZIP compression).
Result<std::vector<uint8_t>> encode_radiance(const float* rgb, int width, int height);
Result<std::vector<uint8_t>> encode_openexr(const float* rgb, int width, int height);

}  // namespace envmap::io
