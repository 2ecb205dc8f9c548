#include "envmapd/png_info.h"

#include <array>
#include <cstring>

namespace envmapd {
namespace {

constexpr std::array<uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

uint32_t be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

}  // namespace

std::optional<PngSize> png_size(std::span<const uint8_t> file) {
  // Signature (8), then the first chunk: length 13 (4), "IHDR" (4), width (4), height (4).
  if (file.size() < 24 || std::memcmp(file.data(), kSignature.data(), kSignature.size()) != 0) return std::nullopt;
  if (be32(file.data() + 8) != 13 || std::memcmp(file.data() + 12, "IHDR", 4) != 0) return std::nullopt;
  const PngSize size{be32(file.data() + 16), be32(file.data() + 20)};
  // The PNG spec caps both at 2^31 - 1 and forbids 0.
  if (size.width == 0 || size.height == 0 || size.width > 0x7FFFFFFFu || size.height > 0x7FFFFFFFu) return std::nullopt;
  return size;
}

}  // namespace envmapd
