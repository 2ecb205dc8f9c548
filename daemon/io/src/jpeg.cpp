#include "io/jpeg.h"

// jpeglib.h uses FILE and size_t without including their headers.
#include <cstdio>
#include <cstdlib>

#include <jpeglib.h>

#include <cassert>
#include <csetjmp>
#include <new>
#include <string>

namespace envmap::io {
namespace {

// libjpeg reports fatal errors by calling error_exit, which must not return: we longjmp back to the
// setjmp in the decode/encode function. The message is formatted into this struct first, because the
// jump unwinds libjpeg's frames.
struct ErrorManager {
  jpeg_error_mgr base;  // first member: libjpeg hands back &base, which is the address of the whole
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

[[noreturn]] void on_error(j_common_ptr cinfo) {
  ErrorManager* err = reinterpret_cast<ErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

// Level -1 is a warning (corrupt or truncated data: see the header); levels >= 0 are trace messages.
void on_message(j_common_ptr cinfo, int level) {
  if (level < 0) on_error(cinfo);
}

void install(ErrorManager& err) {
  jpeg_std_error(&err.base);
  err.base.error_exit = on_error;
  err.base.emit_message = on_message;
  err.message[0] = '\0';
}

// A failure found by us, not libjpeg.
enum class Refusal { None, Dimensions, Cmyk, OutOfMemory };

// What a decode produced; lives in the caller's frame, so the jump skips no destructor of it.
struct DecodeState {
  const uint8_t* data;
  size_t size;
  Image* out;
  Refusal refusal = Refusal::None;
  JDIMENSION width = 0, height = 0;  // as the header declares them, for the refusal's message
};

// Out of line, so that decompress, which calls setjmp, builds no object a longjmp could clobber.
[[gnu::noinline]] bool allocate_image(Image& out, JDIMENSION width, JDIMENSION height) {
  try {
    out = Image(static_cast<int>(width), static_cast<int>(height));
    return true;
  } catch (const std::bad_alloc&) {
    return false;
  }
}

std::string refusal_message(const DecodeState& state) {
  const std::string size = std::to_string(state.width) + "x" + std::to_string(state.height);
  switch (state.refusal) {
    case Refusal::Dimensions:
      return "declares " + size + " pixels; width and height must be in [1, " + std::to_string(kMaxImageDimension) +
             "]";
    case Refusal::Cmyk: return "CMYK JPEGs are not supported (convert to RGB)";
    case Refusal::OutOfMemory: return "out of memory for " + size + " pixels";
    case Refusal::None: break;
  }
  return {};
}

// Only trivially destructible objects are created between setjmp and a possible longjmp in this
// function (cinfo, row pointers), so the jump skips no destructor; the strings of a refusal are made
// by the caller. Returns false on failure, with the message in err.message or state.refusal.
bool decompress(ErrorManager& err, DecodeState& state) {
  jpeg_decompress_struct cinfo;
  cinfo.err = &err.base;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return false;
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, state.data, static_cast<unsigned long>(state.size));
  jpeg_read_header(&cinfo, TRUE);
  const JDIMENSION w = cinfo.image_width, h = cinfo.image_height;
  state.width = w;
  state.height = h;
  if (w < 1 || h < 1 || w > static_cast<JDIMENSION>(kMaxImageDimension) ||
      h > static_cast<JDIMENSION>(kMaxImageDimension))
    state.refusal = Refusal::Dimensions;
  else if (cinfo.jpeg_color_space == JCS_CMYK || cinfo.jpeg_color_space == JCS_YCCK)
    state.refusal = Refusal::Cmyk;
  if (state.refusal != Refusal::None) {
    jpeg_destroy_decompress(&cinfo);
    return false;
  }
  cinfo.out_color_space = JCS_EXT_RGBA;  // libjpeg-turbo writes RGBA with alpha 255 itself
  jpeg_start_decompress(&cinfo);
  if (!allocate_image(*state.out, w, h)) {
    state.refusal = Refusal::OutOfMemory;
    jpeg_destroy_decompress(&cinfo);
    return false;
  }
  const size_t stride = static_cast<size_t>(w) * 4;
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = state.out->rgba.data() + static_cast<size_t>(cinfo.output_scanline) * stride;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return true;
}

struct EncodeState {
  const Image* in;
  int quality;
  unsigned char* buffer = nullptr;  // malloc'ed by libjpeg's memory destination
  unsigned long size = 0;
};

bool compress(ErrorManager& err, EncodeState& state) {
  jpeg_compress_struct cinfo;
  cinfo.err = &err.base;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&cinfo);
    return false;
  }
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, &state.buffer, &state.size);
  cinfo.image_width = static_cast<JDIMENSION>(state.in->width);
  cinfo.image_height = static_cast<JDIMENSION>(state.in->height);
  cinfo.input_components = 4;
  cinfo.in_color_space = JCS_EXT_RGBA;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, state.quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  const size_t stride = static_cast<size_t>(state.in->width) * 4;
  while (cinfo.next_scanline < cinfo.image_height) {
    // libjpeg's API is not const-correct; it only reads the rows.
    JSAMPROW row = const_cast<JSAMPROW>(state.in->rgba.data() + static_cast<size_t>(cinfo.next_scanline) * stride);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  return true;
}

}  // namespace

Result<Image> decode_jpeg(const uint8_t* data, size_t size, std::string_view what) {
  const std::string who(what);
  if (data == nullptr || size == 0) return Error{who + ": empty JPEG data"};
  ErrorManager err;
  install(err);
  Image image;
  DecodeState state{data, size, &image};
  if (!decompress(err, state))
    return Error{who +
                 ": JPEG: " + (state.refusal == Refusal::None ? std::string(err.message) : refusal_message(state))};
  return image;
}

Result<std::vector<uint8_t>> encode_jpeg(const Image& image, int quality) {
  assert(quality >= 1 && quality <= 100);
  if (image.empty() || image.rgba.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 4)
    return Error{"encode_jpeg: the image is empty or inconsistent"};
  if (image.width > kMaxImageDimension || image.height > kMaxImageDimension)
    return Error{"encode_jpeg: the image is too large"};
  ErrorManager err;
  install(err);
  EncodeState state{&image, quality};
  const bool ok = compress(err, state);
  std::vector<uint8_t> bytes;
  if (ok) bytes.assign(state.buffer, state.buffer + state.size);
  std::free(state.buffer);
  if (!ok) return Error{std::string("encode_jpeg: ") + err.message};
  return bytes;
}

}  // namespace envmap::io
