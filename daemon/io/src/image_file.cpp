#include "io/image_file.h"

#include <algorithm>
#include <array>

#include "io/file_bytes.h"
#include "io/jpeg.h"

namespace envmap::io {

ImageFormat sniff_image_format(const uint8_t* data, size_t size) {
  static constexpr std::array<uint8_t, 8> kPng = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  static constexpr std::array<uint8_t, 3> kJpeg = {0xFF, 0xD8, 0xFF};  // SOI, then any marker
  if (data == nullptr) return ImageFormat::Unknown;
  if (size >= kPng.size() && std::equal(kPng.begin(), kPng.end(), data)) return ImageFormat::Png;
  if (size >= kJpeg.size() && std::equal(kJpeg.begin(), kJpeg.end(), data)) return ImageFormat::Jpeg;
  return ImageFormat::Unknown;
}

Result<Image> decode_image(const uint8_t* data, size_t size, std::string_view what) {
  const std::string who(what);
  switch (sniff_image_format(data, size)) {
    case ImageFormat::Png: {
      Result<Image> img = decode_png(data, size);
      if (!img) return Error{who + ": " + img.error().message};
      return img;
    }
    case ImageFormat::Jpeg: return decode_jpeg(data, size, what);
    case ImageFormat::Unknown: break;
  }
  return Error{who + ": neither a PNG nor a JPEG file (" + std::to_string(size) + " bytes)"};
}

Result<Image> read_image_file(const std::string& path) {
  Result<std::vector<uint8_t>> bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  return decode_image(bytes->data(), bytes->size(), path);
}

}  // namespace envmap::io
