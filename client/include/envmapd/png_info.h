// The width and height a PNG file declares, read from its signature and IHDR chunk without decoding
// anything: what upload_environment's image descriptors need (SPEC.md §5.5; the daemon decodes).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

namespace envmapd {

struct PngSize {
  uint32_t width = 0;
  uint32_t height = 0;
};

// Nothing when the bytes do not start with the PNG signature and a well-formed IHDR header.
std::optional<PngSize> png_size(std::span<const uint8_t> file);

}  // namespace envmapd
