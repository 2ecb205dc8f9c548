#include <gtest/gtest.h>

#include <fstream>

#include "io/file_bytes.h"
#include "io/image_file.h"
#include "io/jpeg.h"
#include "io_test_support.h"

namespace envmap::io {
namespace {

using namespace testing;

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

TEST(ImageFile, SniffsBySignatureNotByName) {
  const Image img = marked_face(0, 8);
  const std::vector<uint8_t> png = encode_png(img).value();
  const std::vector<uint8_t> jpg = encode_jpeg(img).value();
  EXPECT_EQ(sniff_image_format(png.data(), png.size()), ImageFormat::Png);
  EXPECT_EQ(sniff_image_format(jpg.data(), jpg.size()), ImageFormat::Jpeg);
  EXPECT_EQ(sniff_image_format(png.data(), 4), ImageFormat::Unknown);
  EXPECT_EQ(sniff_image_format(nullptr, 0), ImageFormat::Unknown);

  const std::string dir = scratch_dir("image_file");
  write_bytes(dir + "/really_a_png.jpg", png);
  Result<Image> back = read_image_file(dir + "/really_a_png.jpg");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(same_image(back.value(), img));
  write_bytes(dir + "/face.jpeg", jpg);
  ASSERT_TRUE(read_image_file(dir + "/face.jpeg").ok());
}

TEST(ImageFile, ErrorsNameThePath) {
  const std::string dir = scratch_dir("image_file_errors");
  auto expect_error_naming = [](const std::string& path, const std::string& what) {
    Result<Image> r = read_image_file(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
  };
  expect_error_naming(dir + "/missing.png", "cannot open");
  expect_error_naming(dir, "not a regular file");
  write_bytes(dir + "/text.png", {'h', 'e', 'l', 'l', 'o'});
  expect_error_naming(dir + "/text.png", "not a PNG, JPEG, Radiance HDR or OpenEXR file");
  std::vector<uint8_t> png = encode_png(marked_face(1, 16)).value();
  png.resize(png.size() / 2);
  write_bytes(dir + "/truncated.png", png);
  expect_error_naming(dir + "/truncated.png", "truncated.png: ");
  write_bytes(dir + "/empty.jpg", {});
  expect_error_naming(dir + "/empty.jpg", "not a PNG, JPEG, Radiance HDR or OpenEXR file");
}

TEST(ImageFile, SizeCapIsCheckedBeforeReading) {
  const std::string dir = scratch_dir("image_file_cap");
  write_bytes(dir + "/big.bin", std::vector<uint8_t>(1000, 0));
  Result<std::vector<uint8_t>> r = read_file_bytes(dir + "/big.bin", 999);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("larger than the limit"), std::string::npos) << r.error().message;
  EXPECT_EQ(read_file_bytes(dir + "/big.bin", 1000).value().size(), 1000u);
}

}  // namespace
}  // namespace envmap::io
