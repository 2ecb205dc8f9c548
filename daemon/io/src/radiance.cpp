// Radiance RGBE (.hdr) files through stb_image (io/hdr_image.h). The stb_image of Debian 12
// (2022-09) reads past the end of a buffer as zeros, so a file cut at a scanline boundary would
// decode to a black band without complaint, and it loops forever on a run-length scanline with a
// zero-length literal run (a hostile upload would hang the decode thread). So the pixel data is
// walked first, with stb's own rules, and only a complete, well-formed file reaches the decoder.
#include <stb_image.h>
#include <stb_image_write.h>

#include <climits>
#include <cstring>
#include <memory>
#include <string>

#include "io/hdr_image.h"

namespace envmap::io {
namespace {

// stb's reasons are terse keys ("unsupported data layout"); say what they mean for a .hdr file.
std::string explain(const char* reason) {
  const std::string r = reason ? reason : "unknown error";
  if (r == "unsupported format") return "unsupported format (only FORMAT=32-bit_rle_rgbe is read, not XYZE)";
  if (r == "unsupported data layout")
    return "unsupported orientation (only \"-Y height +X width\", rows top to bottom, is read)";
  if (r == "not HDR") return "not a Radiance file (no #?RADIANCE or #?RGBE line)";
  return r;
}

std::string size_text(ImageSize s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

// Where the pixel data begins, as stb's header reader sees it: after the signature line, the lines up
// to one that is empty (or starts with a NUL byte, which stb also takes as empty), and the resolution
// line. 0 when a line has no end: the header is cut short.
size_t pixel_data_offset(const uint8_t* data, size_t size) {
  size_t pos = 0;
  auto next_line = [&]() -> bool {  // moves past one line; false at the end of the data
    const void* nl = std::memchr(data + pos, '\n', size - pos);
    if (nl == nullptr) return false;
    pos = static_cast<size_t>(static_cast<const uint8_t*>(nl) - data) + 1;
    return true;
  };
  if (!next_line()) return 0;  // the signature
  for (;;) {
    if (pos >= size) return 0;
    const bool empty = data[pos] == '\n' || data[pos] == 0;
    if (!next_line()) return 0;
    if (empty) break;
  }
  return next_line() ? pos : 0;  // the resolution line
}

// Why stbi_info refused a file that starts with the signature (its own reason is only "unknown image
// type", the last format it tried): the header's lines as stbi__hdr_info reads them.
std::string header_problem(const uint8_t* data, size_t size) {
  const size_t offset = pixel_data_offset(data, size);
  if (offset == 0) return "truncated header";
  const std::string header(reinterpret_cast<const char*>(data), offset);
  if (header.find("\nFORMAT=32-bit_rle_rgbe\n") == std::string::npos)
    return "unsupported format (only FORMAT=32-bit_rle_rgbe is read, not XYZE)";
  const size_t line = header.rfind('\n', offset - 2) + 1;
  const std::string resolution = header.substr(line, offset - 1 - line);
  if (resolution.rfind("-Y ", 0) != 0 || resolution.find(" +X ") == std::string::npos)
    return "unsupported orientation \"" + resolution + "\" (only \"-Y height +X width\", rows top to bottom, is read)";
  return "bad header (it needs FORMAT=32-bit_rle_rgbe, an empty line, then \"-Y height +X width\")";
}

// The scanlines from `pos` on, by the rules of stb's loader (stbi__hdr_load): "" when they are all
// there and well formed, else why not.
std::string check_scanlines(const uint8_t* data, size_t size, size_t pos, int width, int height) {
  const uint64_t flat_bytes = uint64_t{4} * static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  const auto flat = [&]() -> std::string {
    if (size - pos >= flat_bytes) return "";
    return "truncated (the file ends " + std::to_string(flat_bytes - (size - pos)) + " bytes short of its " +
           std::to_string(width) + "x" + std::to_string(height) + " flat pixels)";
  };
  int row = 0;
  const auto truncated = [&]() {
    return "truncated (the file's " + std::to_string(size) + " bytes end in row " + std::to_string(row) + " of " +
           std::to_string(height) + ")";
  };
  if (width < 8 || width >= 32768) return flat();
  for (; row < height; ++row) {
    if (size - pos < 4) return truncated();
    const uint8_t* p = data + pos;
    if (p[0] != 2 || p[1] != 2 || (p[2] & 0x80) != 0)
      // Not run-length encoded: stb reads every texel of the image flat from here.
      return flat();
    if (((p[2] << 8) | p[3]) != width)
      return "corrupt run-length data (row " + std::to_string(row) + " says " + std::to_string((p[2] << 8) | p[3]) +
             " texels, the image is " + std::to_string(width) + " wide)";
    pos += 4;
    for (int channel = 0; channel < 4; ++channel)
      for (int done = 0; done < width;) {
        if (pos >= size) return truncated();
        const int count = data[pos++];
        const int run = count > 128 ? count - 128 : count;
        const uint64_t payload = count > 128 ? 1 : static_cast<uint64_t>(count);
        if (run == 0 || run > width - done)
          return "corrupt run-length data (row " + std::to_string(row) + ": a run of " + std::to_string(run) +
                 " where " + std::to_string(width - done) + " texels are left)";
        if (size - pos < payload) return truncated();
        pos += payload;
        done += run;
      }
  }
  return "";
}

}  // namespace

bool is_radiance_hdr(const uint8_t* data, size_t size) {
  static constexpr char kRadiance[] = "#?RADIANCE";
  static constexpr char kRgbe[] = "#?RGBE";
  auto starts = [&](const char* sig, size_t n) {
    return data != nullptr && size >= n && std::memcmp(data, sig, n) == 0;
  };
  return starts(kRadiance, sizeof kRadiance - 1) || starts(kRgbe, sizeof kRgbe - 1);
}

Result<ImageSize> radiance_size(const uint8_t* data, size_t size, std::string_view what) {
  const std::string who = std::string(what) + ": Radiance HDR: ";
  if (data == nullptr || size == 0) return Error{who + "the file is empty"};
  if (size > static_cast<size_t>(INT_MAX)) return Error{who + std::to_string(size) + " bytes is too large"};
  ImageSize got;
  int comp = 0;
  if (!stbi_info_from_memory(data, static_cast<int>(size), &got.width, &got.height, &comp))
    return Error{who + header_problem(data, size)};
  return got;
}

Result<Image> decode_radiance(const uint8_t* data, size_t size, std::string_view what, const ToneMapping& tone,
                              std::optional<ImageSize> expected) {
  const std::string who = std::string(what) + ": Radiance HDR: ";
  if (data == nullptr || size == 0) return Error{who + "the file is empty"};
  if (size > static_cast<size_t>(INT_MAX)) return Error{who + std::to_string(size) + " bytes is too large"};
  const int length = static_cast<int>(size);
  ImageSize got;
  int comp = 0;
  if (!stbi_info_from_memory(data, length, &got.width, &got.height, &comp))
    return Error{who + header_problem(data, size)};
  if (got.width < 1 || got.height < 1 || got.width > kMaxImageDimension || got.height > kMaxImageDimension)
    return Error{who + size_text(got) + " is outside 1.." + std::to_string(kMaxImageDimension) + " texels a side",
                 ErrorKind::LimitExceeded};
  if (expected && got != *expected)
    return Error{who + "the file is " + size_text(got) + ", the request says " + size_text(*expected)};
  const size_t offset = pixel_data_offset(data, size);
  if (offset == 0) return Error{who + "truncated header"};
  if (const std::string bad = check_scanlines(data, size, offset, got.width, got.height); !bad.empty())
    return Error{who + bad};

  int w = 0, h = 0;
  std::unique_ptr<float, void (*)(void*)> pixels(stbi_loadf_from_memory(data, length, &w, &h, &comp, 4),
                                                 stbi_image_free);
  if (!pixels) return Error{who + explain(stbi_failure_reason())};
  if (w != got.width || h != got.height) return Error{who + "the header changed between two reads"};
  Image out(w, h);
  for (int y = 0; y < h; ++y)
    tone_map_row(pixels.get() + static_cast<size_t>(y) * static_cast<size_t>(w) * 4, w, tone, out.pixel(0, y));
  return out;
}

Result<std::vector<uint8_t>> encode_radiance(const float* rgb, int width, int height) {
  if (rgb == nullptr || width < 1 || height < 1) return Error{"Radiance HDR: nothing to encode"};
  std::vector<uint8_t> out;
  auto append = [](void* context, void* bytes, int n) {
    auto* v = static_cast<std::vector<uint8_t>*>(context);
    const auto* b = static_cast<const uint8_t*>(bytes);
    v->insert(v->end(), b, b + n);
  };
  if (!stbi_write_hdr_to_func(append, &out, width, height, 3, rgb))
    return Error{"Radiance HDR: stb_image_write failed"};
  return out;
}

}  // namespace envmap::io
