// Radiance HDR and OpenEXR decoding (io/hdr_image.h) from small files made here: exact values after
// tone mapping, both through decode_image and as environments (a panorama, a face set), and broken
// files: every truncation, bad headers, absurd sizes, unsupported variants. Each error must name the
// file and say why.
#include <gtest/gtest.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include "geometry/cube_face.h"
#include "io/environment_source.h"
#include "io/file_bytes.h"
#include "io/hdr_image.h"
#include "io/image_file.h"
#include "io_test_support.h"

namespace envmap::io {
namespace {

// Grey texels of 2^k, k from -6 to 10 across the row, shifted by the row: exact in RGBE (8-bit
// mantissa, shared exponent) and in half floats, so the decoded codes can be predicted exactly.
std::vector<float> powers_of_two(int w, int h) {
  std::vector<float> rgb(static_cast<size_t>(w) * static_cast<size_t>(h) * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float v = std::exp2(static_cast<float>((x + y) % 17 - 6));
      for (int c = 0; c < 3; ++c)
        rgb[(static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)) * 3 + static_cast<size_t>(c)] =
            v;
    }
  return rgb;
}

void expect_tone_mapped(const Image& img, const std::vector<float>& rgb, float exposure) {
  ASSERT_FALSE(img.empty());
  const float multiplier = std::exp2(exposure);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const size_t i = (static_cast<size_t>(y) * static_cast<size_t>(img.width) + static_cast<size_t>(x)) * 3;
      const uint8_t* p = img.pixel(x, y);
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(p[c], tone_map_channel(rgb[i + static_cast<size_t>(c)], multiplier)) << x << "," << y;
      ASSERT_EQ(p[3], 255);
    }
}

std::vector<uint8_t> radiance(const std::vector<float>& rgb, int w, int h) {
  Result<std::vector<uint8_t>> bytes = encode_radiance(rgb.data(), w, h);
  EXPECT_TRUE(bytes.ok());
  return bytes.ok() ? bytes.value() : std::vector<uint8_t>{};
}

std::vector<uint8_t> openexr(const std::vector<float>& rgb, int w, int h) {
  Result<std::vector<uint8_t>> bytes = encode_openexr(rgb.data(), w, h);
  EXPECT_TRUE(bytes.ok());
  return bytes.ok() ? bytes.value() : std::vector<uint8_t>{};
}

DecodeOptions exposed(float stops) {
  DecodeOptions o;
  o.tone.exposure_stops = stops;
  return o;
}
DecodeOptions sized(ImageSize size, ImageFormat require = ImageFormat::Unknown) {
  DecodeOptions o;
  o.expected = size;
  o.require = require;
  return o;
}
DecodeOptions requiring(ImageFormat format) {
  DecodeOptions o;
  o.require = format;
  return o;
}

std::vector<uint8_t> bytes_of(const std::string& text) { return {text.begin(), text.end()}; }

void write_file(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The error of decoding `bytes` as "sky.x"; it must exist and name the file.
std::string decode_error(const std::vector<uint8_t>& bytes, const DecodeOptions& options = {}) {
  Result<Image> img = decode_image(bytes.data(), bytes.size(), "sky.x", options);
  if (img.ok()) return "decoded";
  EXPECT_EQ(img.error().message.rfind("sky.x: ", 0), 0u) << img.error().message;
  return img.error().message;
}

// Both formats hold powers_of_two exactly, so their suites check a decoded file the same way: `file`
// (named `name`) decodes at each exposure to a w x h image whose every texel is rgb tone mapped.
void expect_decodes_exactly(const std::vector<uint8_t>& file, const std::string& name, const std::vector<float>& rgb,
                            int w, int h, std::initializer_list<float> exposures) {
  for (float exposure : exposures) {
    SCOPED_TRACE(name + " at exposure " + std::to_string(exposure));
    Result<Image> img = decode_image(file.data(), file.size(), name, exposed(exposure));
    ASSERT_TRUE(img.ok()) << img.error().message;
    EXPECT_EQ(img->width, w);
    EXPECT_EQ(img->height, h);
    expect_tone_mapped(img.value(), rgb, exposure);
  }
}

// Every proper prefix of `file` is an error naming the file (decode_error checks the name), whatever
// the format: a cut file must never decode.
void expect_every_truncation_fails(const std::vector<uint8_t>& file) {
  for (size_t n = 0; n < file.size(); ++n) {
    const std::vector<uint8_t> cut(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(n));
    const std::string error = decode_error(cut);
    ASSERT_NE(error, "decoded") << n << " of " << file.size() << " bytes";
  }
}

TEST(RadianceHdr, DecodesRunLengthAndFlatFilesExactly) {
  for (int w : {4, 33}) {  // under 8 texels wide stb writes flat scanlines, else run-length encoded
    const int h = 5;
    const std::vector<float> rgb = powers_of_two(w, h);
    const std::vector<uint8_t> file = radiance(rgb, w, h);
    EXPECT_EQ(sniff_image_format(file.data(), file.size()), ImageFormat::RadianceHdr);
    ASSERT_NO_FATAL_FAILURE(expect_decodes_exactly(file, "sky.hdr", rgb, w, h, {0.0f, -3.0f, 2.5f}));
  }
}

TEST(RadianceHdr, EveryTruncationIsAnErrorNamingTheFile) {
  const std::vector<uint8_t> file = radiance(powers_of_two(16, 4), 16, 4);
  ASSERT_NO_FATAL_FAILURE(expect_every_truncation_fails(file));
  // Cut exactly after a whole scanline: stb alone would return the last rows black.
  const size_t header = std::string_view(reinterpret_cast<const char*>(file.data()), file.size()).find("+X 16\n") + 6;
  const std::vector<uint8_t> cut(file.begin(),
                                 file.begin() + static_cast<std::ptrdiff_t>(header + (file.size() - header) / 2));
  EXPECT_NE(decode_error(cut).find("sky.x: Radiance HDR: truncated"), std::string::npos) << decode_error(cut);
}

// stb_image 2022-09 loops forever on a zero-length literal run; the scanline check refuses it first.
TEST(RadianceHdr, ZeroLengthRunsAndWrongScanlineLengthsAreRefusedNotDecoded) {
  const std::string header = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 8\n";
  std::string zero = header + std::string("\x02\x02\x00\x08", 4) + std::string(1, '\0') + std::string(64, '\x10');
  EXPECT_NE(decode_error(bytes_of(zero)).find("corrupt run-length data (row 0: a run of 0 where 8 texels are left)"),
            std::string::npos)
      << decode_error(bytes_of(zero));
  std::string overlong = header + std::string("\x02\x02\x00\x08", 4) + "\x89" + std::string(64, '\x10');  // a run of 9
  EXPECT_NE(decode_error(bytes_of(overlong)).find("a run of 9 where 8 texels are left"), std::string::npos);
  std::string wrong = header + std::string("\x02\x02\x00\x09", 4) + std::string(64, '\x10');
  EXPECT_NE(decode_error(bytes_of(wrong)).find("row 0 says 9 texels, the image is 8 wide"), std::string::npos);
  // Four runs of 8 (one per channel): a whole, valid row.
  std::string good = header + std::string("\x02\x02\x00\x08", 4) + "\x88\x80\x88\x80\x88\x80\x88\x81";
  EXPECT_EQ(decode_error(bytes_of(good)), "decoded");
}

TEST(RadianceHdr, BadHeadersSayWhy) {
  const std::string rows(16 * 4, '\x80');  // flat RGBE bytes for a 4x4 image
  EXPECT_NE(
      decode_error(bytes_of("#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 4 +X 4\n" + rows)).find("unsupported format"),
      std::string::npos);
  EXPECT_NE(decode_error(bytes_of("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n+Y 4 +X 4\n" + rows))
                .find("unsupported orientation"),
            std::string::npos);
  EXPECT_NE(decode_error(bytes_of("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 0 +X 4\n" + rows)).find("outside 1..16384"),
            std::string::npos);
  // An absurd size is refused from the header, before memory for it is asked for.
  Result<Image> huge = decode_image(nullptr, 0, "x", {});
  EXPECT_FALSE(huge.ok());
  const std::vector<uint8_t> big = bytes_of("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 20000 +X 40000\n");
  Result<Image> refused = decode_image(big.data(), big.size(), "big.hdr");
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().kind, ErrorKind::LimitExceeded);
  EXPECT_NE(refused.error().message.find("big.hdr: Radiance HDR: 40000x20000 is outside"), std::string::npos)
      << refused.error().message;
}

TEST(RadianceHdr, ExpectedSizeAndRequiredFormatAreChecked) {
  const std::vector<uint8_t> file = radiance(powers_of_two(16, 8), 16, 8);
  EXPECT_NE(decode_error(file, sized(ImageSize{16, 9})).find("the file is 16x8, the request says 16x9"),
            std::string::npos);
  EXPECT_NE(
      decode_error(file, requiring(ImageFormat::OpenExr)).find("declared OpenEXR, but its signature is Radiance HDR"),
      std::string::npos);
  EXPECT_EQ(decode_error(file, sized(ImageSize{16, 8}, ImageFormat::RadianceHdr)), "decoded");
}

TEST(OpenExr, DecodesExactly) {
  const int w = 23, h = 7;
  const std::vector<float> rgb = powers_of_two(w, h);
  const std::vector<uint8_t> file = openexr(rgb, w, h);
  EXPECT_EQ(sniff_image_format(file.data(), file.size()), ImageFormat::OpenExr);
  ASSERT_NO_FATAL_FAILURE(expect_decodes_exactly(file, "sky.exr", rgb, w, h, {0.0f, -4.0f, 1.0f}));
  EXPECT_NE(decode_error(file, sized(ImageSize{w, h + 1})).find("the file is 23x7, the request says 23x8"),
            std::string::npos);
}

TEST(OpenExr, EveryTruncationIsAnErrorNamingTheFile) {
  const std::vector<uint8_t> file = openexr(powers_of_two(16, 40), 16, 40);  // ZIP blocks of 16 rows: 3 chunks
  expect_every_truncation_fails(file);
}

TEST(OpenExr, CorruptAndUnsupportedFilesSayWhy) {
  std::vector<uint8_t> file = openexr(powers_of_two(16, 16), 16, 16);
  // Garbage after the magic number.
  std::vector<uint8_t> garbage(file.begin(), file.begin() + 4);
  garbage.resize(300, 0xA5);
  EXPECT_NE(decode_error(garbage).find("OpenEXR"), std::string::npos);
  // Flipped bytes all over the pixel data: an error or an image, never a crash (ASan watches).
  for (size_t i = file.size() / 2; i < file.size(); i += 7) {
    std::vector<uint8_t> corrupt = file;
    corrupt[i] ^= 0x5A;
    (void)decode_image(corrupt.data(), corrupt.size(), "sky.x");
  }
  // A file with only a depth channel has no colour to show.
  const std::string dir = testing::scratch_dir("openexr_depth");
  const std::string path = dir + "/depth.exr";
  {
    Imf::Header header(4, 4);
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    std::vector<float> z(16, 1.0f);
    Imf::FrameBuffer fb;
    fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float), 4 * sizeof(float)));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(4);
  }
  Result<Image> depth = read_image_file(path);
  ASSERT_FALSE(depth.ok());
  EXPECT_EQ(depth.error().message,
            path + ": OpenEXR: no R, G, B or Y channel (only channels this reader does not map to colour)");
}

TEST(HdrEnvironment, PanoramaAndFaceSetsLoadThroughLoadEnvironment) {
  const std::string dir = testing::scratch_dir("hdr_environment");
  // A 2:1 panorama, 4.0 everywhere above the horizon, 0.25 below.
  const int w = 64, h = 32;
  std::vector<float> rgb(static_cast<size_t>(w * h * 3));
  for (int y = 0; y < h; ++y)
    for (int i = 0; i < w * 3; ++i) rgb[static_cast<size_t>(y * w * 3 + i)] = y < h / 2 ? 4.0f : 0.25f;
  write_file(dir + "/pano.hdr", radiance(rgb, w, h));
  EnvironmentSource pano;
  pano.kind = EnvironmentKind::EquirectFile;
  pano.path = dir + "/pano.hdr";
  pano.face_size = 8;
  pano.tone.exposure_stops = -1.0f;
  Result<FaceImages> faces = load_environment(pano);
  ASSERT_TRUE(faces.ok()) << faces.error().message;
  EXPECT_EQ(faces.value()[face_index(CubeFace::PosY)].pixel(4, 4)[0], tone_map_channel(2.0f, 1.0f));
  EXPECT_EQ(faces.value()[face_index(CubeFace::NegY)].pixel(4, 4)[0], tone_map_channel(0.125f, 1.0f));

  // Six EXR faces, each its own value.
  EnvironmentSource set;
  set.kind = EnvironmentKind::FaceFiles;
  for (int f = 0; f < 6; ++f) {
    std::vector<float> face(8 * 8 * 3, std::exp2(static_cast<float>(f - 2)));
    set.face_paths[static_cast<size_t>(f)] = dir + "/f" + std::to_string(f) + ".exr";
    write_file(set.face_paths[static_cast<size_t>(f)], openexr(face, 8, 8));
  }
  Result<FaceImages> six = load_environment(set);
  ASSERT_TRUE(six.ok()) << six.error().message;
  for (int f = 0; f < 6; ++f)
    EXPECT_EQ(six.value()[static_cast<size_t>(f)].pixel(3, 3)[1],
              tone_map_channel(std::exp2(static_cast<float>(f - 2)), 1.0f));

  // A broken face names its file; an exposure out of range is refused before anything is read.
  write_file(set.face_paths[3], bytes_of("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8 +X 8\n"));
  Result<FaceImages> broken = load_environment(set);
  ASSERT_FALSE(broken.ok());
  EXPECT_EQ(broken.error().message.rfind(set.face_paths[3] + ": Radiance HDR: truncated", 0), 0u)
      << broken.error().message;
  pano.tone.exposure_stops = 17.0f;
  Result<FaceImages> bright = load_environment(pano);
  ASSERT_FALSE(bright.ok());
  EXPECT_EQ(bright.error().message, "environment: exposure 17 stops is outside [-16, 16]");
}

}  // namespace
}  // namespace envmap::io
