// Reads a PNG's dimensions from its signature and IHDR chunk without decoding it (the library has no
// dependencies; the daemon decodes with libpng). Checking them early rejects a small file that would
// inflate to a huge image before anything allocates for it. Public, for the client library too (its
// png_size adds the PNG specification's range on top).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

namespace envmap::protocol {

struct PngSize {
  uint32_t width = 0;
  uint32_t height = 0;
};

// The IHDR width and height, or nothing when the bytes do not start with a PNG signature followed
// by a 13-byte IHDR chunk.
std::optional<PngSize> read_png_size(std::span<const uint8_t> file);

}  // namespace envmap::protocol
