// OpenEXR files through the OpenEXR 3.1 library (io/hdr_image.h), read from memory through an
// Imf::IStream over the bytes, on the calling thread only (no OpenEXR worker threads: the daemon
// decodes on its decode thread, and its memory estimate counts one decode at a time).
#include <Iex.h>
#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfRgbaFile.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "io/hdr_image.h"

namespace envmap::io {
namespace {

class MemoryIStream final : public Imf::IStream {
 public:
  MemoryIStream(const uint8_t* data, size_t size) : Imf::IStream("memory"), data_(data), size_(size) {}
  bool read(char c[], int n) override {
    if (n < 0 || static_cast<uint64_t>(n) > size_ - pos_) throw Iex::InputExc("unexpected end of file (truncated)");
    std::memcpy(c, data_ + pos_, static_cast<size_t>(n));
    pos_ += static_cast<uint64_t>(n);
    return pos_ < size_;
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = std::min<uint64_t>(pos, size_); }

 private:
  const uint8_t* data_;
  uint64_t size_;
  uint64_t pos_ = 0;
};

class MemoryOStream final : public Imf::OStream {
 public:
  MemoryOStream() : Imf::OStream("memory") {}
  void write(const char c[], int n) override {
    if (pos_ + static_cast<uint64_t>(n) > bytes.size()) bytes.resize(pos_ + static_cast<uint64_t>(n));
    std::memcpy(bytes.data() + pos_, c, static_cast<size_t>(n));
    pos_ += static_cast<uint64_t>(n);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }
  std::vector<uint8_t> bytes;

 private:
  uint64_t pos_ = 0;
};

std::string size_text(ImageSize s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

}  // namespace

bool is_openexr(const uint8_t* data, size_t size) {
  static constexpr uint8_t kMagic[4] = {0x76, 0x2f, 0x31, 0x01};  // 20000630, little-endian
  return data != nullptr && size >= sizeof kMagic && std::memcmp(data, kMagic, sizeof kMagic) == 0;
}

Result<ImageSize> openexr_size(const uint8_t* data, size_t size, std::string_view what) {
  const std::string who = std::string(what) + ": OpenEXR: ";
  if (!is_openexr(data, size)) return Error{who + "not an OpenEXR file (no magic number 76 2f 31 01)"};
  try {
    MemoryIStream stream(data, size);
    Imf::RgbaInputFile file(stream, 0);
    const Imath::Box2i& window = file.dataWindow();
    const int64_t w = int64_t{window.max.x} - window.min.x + 1, h = int64_t{window.max.y} - window.min.y + 1;
    if (w < 1 || h < 1 || w > kMaxImageDimension || h > kMaxImageDimension)
      return Error{who + "data window " + std::to_string(w) + "x" + std::to_string(h) + " is outside 1.." +
                   std::to_string(kMaxImageDimension) + " texels a side"};
    return ImageSize{static_cast<int>(w), static_cast<int>(h)};
  } catch (const std::exception& e) {
    return Error{who + e.what()};
  }
}

Result<Image> decode_openexr(const uint8_t* data, size_t size, std::string_view what, const ToneMapping& tone,
                             std::optional<ImageSize> expected) {
  const std::string who = std::string(what) + ": OpenEXR: ";
  if (!is_openexr(data, size)) return Error{who + "not an OpenEXR file (no magic number 76 2f 31 01)"};
  try {
    MemoryIStream stream(data, size);
    Imf::RgbaInputFile file(stream, 0);  // 0: no worker threads
    const Imath::Box2i window = file.dataWindow();
    const int64_t w64 = int64_t{window.max.x} - window.min.x + 1, h64 = int64_t{window.max.y} - window.min.y + 1;
    if (w64 < 1 || h64 < 1 || w64 > kMaxImageDimension || h64 > kMaxImageDimension)
      return Error{who + "data window " + std::to_string(w64) + "x" + std::to_string(h64) + " is outside 1.." +
                       std::to_string(kMaxImageDimension) + " texels a side",
                   ErrorKind::LimitExceeded};
    const ImageSize got{static_cast<int>(w64), static_cast<int>(h64)};
    if (expected && got != *expected)
      return Error{who + "the file is " + size_text(got) + ", the request says " + size_text(*expected)};
    if ((file.channels() & (Imf::WRITE_RGB | Imf::WRITE_Y)) == 0)
      return Error{who + "no R, G, B or Y channel (only channels this reader does not map to colour)"};
    if (!file.isComplete()) return Error{who + "truncated (some pixel blocks are missing)"};
    const size_t width = static_cast<size_t>(got.width);
    std::vector<Imf::Rgba> pixels(width * static_cast<size_t>(got.height));
    file.setFrameBuffer(Imf::ComputeBasePointer(pixels.data(), window), 1, width);
    file.readPixels(window.min.y, window.max.y);
    Image out(got.width, got.height);
    std::vector<float> row(width * 4);
    for (int y = 0; y < got.height; ++y) {
      const Imf::Rgba* in = pixels.data() + static_cast<size_t>(y) * width;
      for (size_t x = 0; x < width; ++x) {
        row[x * 4 + 0] = in[x].r;
        row[x * 4 + 1] = in[x].g;
        row[x * 4 + 2] = in[x].b;
        row[x * 4 + 3] = in[x].a;
      }
      tone_map_row(row.data(), got.width, tone, out.pixel(0, y));
    }
    return out;
  } catch (const std::bad_alloc&) {
    return Error{who + "out of memory"};
  } catch (const std::exception& e) {
    return Error{who + e.what()};
  }
}

Result<std::vector<uint8_t>> encode_openexr(const float* rgb, int width, int height) {
  if (rgb == nullptr || width < 1 || height < 1) return Error{"OpenEXR: nothing to encode"};
  try {
    std::vector<Imf::Rgba> pixels(static_cast<size_t>(width) * static_cast<size_t>(height));
    for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = Imf::Rgba(rgb[i * 3], rgb[i * 3 + 1], rgb[i * 3 + 2], 1.0f);
    MemoryOStream stream;
    {
      Imf::Header header(width, height);
      header.compression() = Imf::ZIP_COMPRESSION;
      Imf::RgbaOutputFile file(stream, header, Imf::WRITE_RGB, 0);
      file.setFrameBuffer(pixels.data(), 1, static_cast<size_t>(width));
      file.writePixels(height);
    }
    return std::move(stream.bytes);
  } catch (const std::exception& e) {
    return Error{std::string("OpenEXR: ") + e.what()};
  }
}

}  // namespace envmap::io
