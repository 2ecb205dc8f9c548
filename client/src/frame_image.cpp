#include "envmapd/frame_image.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include "common/unique_fd.h"

namespace envmapd {

FrameImage FrameImage::from_bytes(std::vector<uint8_t> bytes) {
  FrameImage image;
  image.owned_ = std::move(bytes);
  return image;
}

Expected<FrameImage> FrameImage::map_sealed_memfd(int raw_fd, uint64_t size) {
  const envmap::UniqueFd fd(raw_fd);  // closed on every path: the mapping outlives it
  auto fail = [](std::string what) {
    return Error{.kind = ErrorKind::Protocol, .message = "memfd frame: " + std::move(what)};
  };
  // Without these seals the daemon could shrink the file under our mapping (SIGBUS) or change it.
  constexpr int kNeeded = F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE;
  const int seals = ::fcntl(fd.get(), F_GET_SEALS);
  if (seals < 0) return fail(std::string("not a sealable memfd (") + std::strerror(errno) + ")");
  if ((seals & kNeeded) != kNeeded) return fail("the fd is not sealed against shrink, grow and write");
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return fail(std::string("fstat: ") + std::strerror(errno));
  if (st.st_size < 0 || static_cast<uint64_t>(st.st_size) < size) {
    return fail("the fd holds " + std::to_string(st.st_size) + " bytes, the frame announces " + std::to_string(size));
  }
  if (size == 0) return FrameImage{};  // mmap of 0 bytes is an error; an empty image needs no map
  // The padding envmapd adds is at most an eighth (SPEC.md §6). A file up to a quarter longer is mapped
  // whole (twice that, so a daemon that rounds a little differently still gets whole huge pages); a
  // file longer still is mapped only as far as the image, so a peer cannot make this client reserve
  // address space the image does not need.
  const uint64_t file = static_cast<uint64_t>(st.st_size);
  const uint64_t length = file - size <= size / 4 ? file : size;
  if (length > SIZE_MAX) return fail("image larger than the address space");
  void* map = ::mmap(nullptr, static_cast<size_t>(length), PROT_READ, MAP_SHARED, fd.get(), 0);
  if (map == MAP_FAILED) return fail(std::string("mmap: ") + std::strerror(errno));
  FrameImage image;
  image.map_ = envmap::MappedRegion(map, static_cast<size_t>(length));
  image.mapped_size_ = static_cast<size_t>(size);
  return image;
}

std::span<const uint8_t> FrameImage::bytes() const {
  if (map_.mapped()) return map_.bytes().first(mapped_size_);
  return owned_;
}

}  // namespace envmapd
