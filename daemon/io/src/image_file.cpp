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
  if (is_radiance_hdr(data, size)) return ImageFormat::RadianceHdr;
  if (is_openexr(data, size)) return ImageFormat::OpenExr;
  return ImageFormat::Unknown;
}

std::string_view image_format_label(ImageFormat format) {
  switch (format) {
    case ImageFormat::Png: return "PNG";
    case ImageFormat::Jpeg: return "JPEG";
    case ImageFormat::RadianceHdr: return "Radiance HDR";
    case ImageFormat::OpenExr: return "OpenEXR";
    case ImageFormat::Unknown: break;
  }
  return "unknown";
}

Result<Image> decode_image(const uint8_t* data, size_t size, std::string_view what, const DecodeOptions& options) {
  const std::string who(what);
  const ImageFormat format = sniff_image_format(data, size);
  if (options.require != ImageFormat::Unknown && format != options.require)
    return Error{who + ": declared " + std::string(image_format_label(options.require)) + ", but " +
                 (format == ImageFormat::Unknown ? std::string("its signature is none this reader knows")
                                                 : "its signature is " + std::string(image_format_label(format)))};
  switch (format) {
    case ImageFormat::Png: {
      Result<Image> img = decode_png(data, size);
      if (!img) return Error{who + ": " + img.error().message};
      return img;
    }
    case ImageFormat::Jpeg: return decode_jpeg(data, size, what);
    case ImageFormat::RadianceHdr: return decode_radiance(data, size, what, options.tone, options.expected);
    case ImageFormat::OpenExr: return decode_openexr(data, size, what, options.tone, options.expected);
    case ImageFormat::Unknown: break;
  }
  return Error{who + ": not a PNG, JPEG, Radiance HDR or OpenEXR file (" + std::to_string(size) + " bytes)"};
}

Result<Image> read_image_file(const std::string& path, const DecodeOptions& options) {
  Result<std::vector<uint8_t>> bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  return decode_image(bytes->data(), bytes->size(), path, options);
}

}  // namespace envmap::io
