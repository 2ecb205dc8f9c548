// The image bytes of a rendered frame, wherever they travelled: copied out of the frame body (inline
// delivery) or mapped read-only from the sealed memfd the daemon passed (memfd delivery, zero copy).
// Move-only; a mapping is unmapped when the FrameImage goes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "common/mapped_region.h"
#include "envmapd/client_error.h"

namespace envmapd {

class FrameImage {
 public:
  FrameImage() = default;
  static FrameImage from_bytes(std::vector<uint8_t> bytes);
  // Checks that `fd` is a memfd sealed against shrinking, growing and writing (SPEC.md §6) and at
  // least `size` bytes long, maps it read-only and closes the fd in every case. bytes() is the first
  // `size` bytes. A file padded past the image (the daemon rounds large frames up to whole huge
  // pages) is mapped whole, so that the kernel can map those pages whole: a tenth of the faults.
  static Expected<FrameImage> map_sealed_memfd(int fd, uint64_t size);

  std::span<const uint8_t> bytes() const;
  size_t size() const { return bytes().size(); }
  bool mapped() const { return map_.mapped(); }  // true for a memfd frame

 private:
  std::vector<uint8_t> owned_;
  envmap::MappedRegion map_;  // a memfd frame's file, its padding included
  size_t mapped_size_ = 0;    // the image's bytes at the start of map_
};

}  // namespace envmapd
