// FrameImage::map_sealed_memfd, the client's half of a memfd frame (SPEC.md §6): the image is the
// file's first byte_length bytes, and a file the daemon padded to whole huge pages is mapped whole,
// which /proc/self/maps shows.
#include "envmapd/frame_image.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace envmapd {
namespace {

// A sealed memfd of `file_size` bytes whose first image.size() bytes are `image`, the rest zeros.
int sealed_file(const std::vector<uint8_t>& image, size_t file_size) {
  const int fd = ::memfd_create("frame", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  EXPECT_GE(fd, 0);
  EXPECT_EQ(::ftruncate(fd, static_cast<off_t>(file_size)), 0);
  EXPECT_EQ(::pwrite(fd, image.data(), image.size(), 0), static_cast<ssize_t>(image.size()));
  EXPECT_EQ(::fcntl(fd, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL), 0);
  return fd;
}

// The length of this process's mapping that starts at `start`, from /proc/self/maps.
std::optional<size_t> mapping_length(const void* start) {
  std::ifstream maps("/proc/self/maps");
  const auto wanted = reinterpret_cast<uintptr_t>(start);
  for (std::string line; std::getline(maps, line);) {
    std::istringstream range(line.substr(0, line.find(' ')));
    uintptr_t begin = 0, end = 0;
    char dash = 0;
    range >> std::hex >> begin >> dash >> end;
    if (begin == wanted) return end - begin;
  }
  return std::nullopt;
}

std::vector<uint8_t> pattern(size_t n) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(i * 29 + 3);
  return v;
}

const size_t kPage = static_cast<size_t>(::sysconf(_SC_PAGESIZE));

TEST(FrameImage, APaddedMemfdIsMappedWholeAndShowsOnlyTheImage) {
  const std::vector<uint8_t> image = pattern(7 * kPage + 100);
  const size_t file = 8 * kPage;  // padded by less than an eighth, as the daemon pads
  Expected<FrameImage> f = FrameImage::map_sealed_memfd(sealed_file(image, file), image.size());
  ASSERT_TRUE(f) << f.error().message;
  ASSERT_EQ(f->size(), image.size());
  EXPECT_TRUE(std::equal(image.begin(), image.end(), f->bytes().begin()));
  EXPECT_EQ(mapping_length(f->bytes().data()), file) << "the padding is mapped too";

  // Moving keeps the image's length; the moved-from image is empty.
  FrameImage moved = std::move(f.value());
  EXPECT_EQ(moved.size(), image.size());
  EXPECT_EQ(f->size(), 0u);
}

TEST(FrameImage, AFileFarLongerThanTheImageIsMappedOnlyAsFarAsTheImage) {
  const std::vector<uint8_t> image = pattern(4 * kPage);
  Expected<FrameImage> f = FrameImage::map_sealed_memfd(sealed_file(image, 64 * kPage), image.size());
  ASSERT_TRUE(f) << f.error().message;
  ASSERT_EQ(f->size(), image.size());
  EXPECT_TRUE(std::equal(image.begin(), image.end(), f->bytes().begin()));
  EXPECT_EQ(mapping_length(f->bytes().data()), image.size());
}

TEST(FrameImage, AnExactFileIsMappedAsBefore) {
  const std::vector<uint8_t> image = pattern(3 * kPage + 1);
  Expected<FrameImage> f = FrameImage::map_sealed_memfd(sealed_file(image, image.size()), image.size());
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_EQ(f->size(), image.size());
  EXPECT_TRUE(std::equal(image.begin(), image.end(), f->bytes().begin()));
  EXPECT_EQ(mapping_length(f->bytes().data()), 4 * kPage);  // whole pages, as mmap maps
}

TEST(FrameImage, AFileShorterThanTheImageIsRefused) {
  const std::vector<uint8_t> image = pattern(kPage);
  Expected<FrameImage> f = FrameImage::map_sealed_memfd(sealed_file(image, image.size()), image.size() + 1);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().kind, ErrorKind::Protocol);
}

}  // namespace
}  // namespace envmapd
