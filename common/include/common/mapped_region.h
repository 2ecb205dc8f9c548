// An owned memory mapping: unmapped exactly once, movable, never copied. What UniqueFd is for fds,
// this is for the frame mappings: the daemon's writable memfd (server/memfd.h) and the client's
// read-only view of a sealed one (envmapd/frame_image.h). Header only: the client library installs it.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

namespace envmap {

class MappedRegion {
 public:
  MappedRegion() = default;
  // Takes a mapping mmap returned (not MAP_FAILED) of `size` bytes.
  MappedRegion(void* data, size_t size) : data_(static_cast<uint8_t*>(data)), size_(size) {}
  ~MappedRegion() { reset(); }
  MappedRegion(MappedRegion&& other) noexcept
      : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}
  MappedRegion& operator=(MappedRegion&& other) noexcept {
    if (this != &other) {
      reset();
      data_ = std::exchange(other.data_, nullptr);
      size_ = std::exchange(other.size_, 0);
    }
    return *this;
  }
  MappedRegion(const MappedRegion&) = delete;
  MappedRegion& operator=(const MappedRegion&) = delete;

  uint8_t* data() const { return data_; }
  size_t size() const { return size_; }
  std::span<uint8_t> bytes() const { return {data_, size_}; }
  bool mapped() const { return data_ != nullptr; }
  void reset() {
    if (data_ != nullptr) ::munmap(data_, size_);  // fails only for an argument that was never a mapping
    data_ = nullptr;
    size_ = 0;
  }

 private:
  uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace envmap
