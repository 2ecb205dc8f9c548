#include "protocol/png_header.h"

#include <algorithm>
#include <array>

namespace envmap::protocol {

namespace {

constexpr std::array<uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
constexpr std::array<uint8_t, 4> kIhdr = {'I', 'H', 'D', 'R'};
// Signature, then the IHDR chunk: length (4), type (4), width (4), height (4), ...
constexpr size_t kIhdrLengthOffset = 8;
constexpr size_t kIhdrTypeOffset = 12;
constexpr size_t kWidthOffset = 16;
constexpr size_t kHeightOffset = 20;
constexpr size_t kMinimumPrefix = 24;
constexpr uint32_t kIhdrDataLength = 13;

uint32_t read_be32(std::span<const uint8_t> bytes, size_t offset) {  // PNG is big-endian
  return uint32_t{bytes[offset]} << 24 | uint32_t{bytes[offset + 1]} << 16 | uint32_t{bytes[offset + 2]} << 8 |
         uint32_t{bytes[offset + 3]};
}

}  // namespace

std::optional<PngSize> read_png_size(std::span<const uint8_t> file) {
  if (file.size() < kMinimumPrefix) return std::nullopt;
  if (!std::equal(kPngSignature.begin(), kPngSignature.end(), file.begin())) return std::nullopt;
  if (read_be32(file, kIhdrLengthOffset) != kIhdrDataLength) return std::nullopt;
  if (!std::equal(kIhdr.begin(), kIhdr.end(), file.begin() + kIhdrTypeOffset)) return std::nullopt;
  return PngSize{read_be32(file, kWidthOffset), read_be32(file, kHeightOffset)};
}

}  // namespace envmap::protocol
