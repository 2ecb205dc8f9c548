#include "envmapd/png_info.h"

#include "protocol/png_header.h"

namespace envmapd {

std::optional<PngSize> png_size(std::span<const uint8_t> file) {
  const std::optional<envmap::protocol::PngSize> header = envmap::protocol::read_png_size(file);
  if (!header) return std::nullopt;
  const PngSize size{header->width, header->height};
  // The PNG spec caps both at 2^31 - 1 and forbids 0.
  if (size.width == 0 || size.height == 0 || size.width > 0x7FFFFFFFu || size.height > 0x7FFFFFFFu) return std::nullopt;
  return size;
}

}  // namespace envmapd
