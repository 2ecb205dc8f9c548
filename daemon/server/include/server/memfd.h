// Sealed memory files: the zero-copy delivery of large frames. The daemon writes a frame into a memfd,
// seals it against any change (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE, then F_SEAL_SEAL so the
// seals themselves are final) and passes it with SCM_RIGHTS; the client maps it read-only and can
// trust that the size it checked stays true and that nobody rewrites the pixels under it.
//
// Why a fresh memfd per frame: the client keeps its mapping of a delivered frame for as long as it
// likes, and F_SEAL_WRITE is permanent, so a delivered memfd can never be written again. (Keeping a
// writable mapping and sealing with F_SEAL_FUTURE_WRITE instead would let the daemon recycle the
// memory, but it would also let the daemon change pixels after delivery, and clients check for
// F_SEAL_WRITE: SPEC.md §6.) What can be taken off the frame path is the cost of the new memory:
// MemfdPool prepares memfds ahead of time, sized and with their pages allocated and mapped, so that a
// frame is read back straight into one and then only has to be sealed and sent. What cannot be taken
// off it, the unmapping that sealing waits for, is made cheap by huge pages: a frame's file is padded
// to whole ones (padded_memfd_size), so that it is unmapped as four page-table entries, not 2025.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/mapped_region.h"
#include "common/result.h"
#include "common/unique_fd.h"

namespace envmap::server {

inline constexpr unsigned kFrameSeals = 0x0002u | 0x0004u | 0x0008u | 0x0001u;  // SHRINK|GROW|WRITE|SEAL

// A close-on-exec memfd holding `bytes`, sealed as above. `name` shows in /proc/PID/fd.
Result<UniqueFd> make_sealed_memfd(const char* name, std::span<const uint8_t> bytes);

// The seals on `fd` (F_GET_SEALS), or -1.
int memfd_seals(int fd);

// Where shared memory gets no transparent huge pages (`shmem_enabled`, the file named, selects
// "never" or "deny"), why memfd frames will cost more: a frame is then sealed only after its writable
// mapping of 4 KiB pages is gone, about 2000 page-table entries at 1080p against 4 with 2 MiB pages
// (the measured seal: docs/benchmarks.md, "memfd handover and seal"). Nothing where huge pages are
// on offer, or the file is unreadable (a kernel without THP). The daemon logs it at start; the
// package's tmpfiles snippet envmapd-hugepages.conf selects "advise", under which only mappings that
// ask get huge pages.
std::optional<std::string> small_pages_notice(
    const char* shmem_enabled = "/sys/kernel/mm/transparent_hugepage/shmem_enabled");

// The size of shared memory's transparent huge pages (hpage_pmd_size, 2 MiB on x86-64 and on arm64
// with 4 KiB pages) where memfd mappings that ask for them can get them, or 0 where `shmem_enabled`
// says "never" or "deny" or the files are unreadable. Read once per process.
size_t shmem_huge_page_size();

// How long the memfd of an image of `image_bytes` should be: rounded up to whole huge pages when
// `huge_page` is not 0 and the rounding adds at most an eighth, else the image's own length. Why: a
// huge page that the file ends inside cannot be mapped whole (the kernel maps only what is inside
// the file), so its 2 MiB are allocated, mapped and unmapped as up to 512 small pages. A 1080p frame
// (8 294 400 bytes, 3.96 huge pages) padded by 94 KB to 4 whole ones is allocated as 4 huge pages,
// and its unmapping (which sealing waits for) and the client's faults are 4 page-table entries each
// (measured: docs/benchmarks.md, "memfd handover and seal"). SPEC.md §6 lets the file be longer than
// byte_length.
size_t padded_memfd_size(size_t image_bytes, size_t huge_page);
// padded_memfd_size with this process's shmem_huge_page_size(): the memory a raw memfd frame takes.
size_t frame_memfd_size(size_t image_bytes);

// A memfd that is still being filled: close-on-exec, sealable, `file_size` bytes long
// (frame_memfd_size(size) unless told; at least `size`) and mapped writable whole with every page
// already allocated (MADV_POPULATE_WRITE), so that writing the frame into bytes() (with
// glReadPixels, say) takes no page faults. The padding past `size` stays zero. seal() ends the
// writing for good.
class WritableMemfd {
 public:
  static Result<WritableMemfd> create(const char* name, size_t size) {
    return create(name, size, frame_memfd_size(size));
  }
  static Result<WritableMemfd> create(const char* name, size_t size, size_t file_size);
  // Move-only (a moved-from one is empty); the destructor unmaps and closes an unsealed memfd.
  WritableMemfd(WritableMemfd&& other) noexcept
      : fd_(std::move(other.fd_)), map_(std::move(other.map_)), size_(std::exchange(other.size_, 0)) {}
  WritableMemfd& operator=(WritableMemfd&& other) noexcept {
    fd_ = std::move(other.fd_);
    map_ = std::move(other.map_);
    size_ = std::exchange(other.size_, 0);
    return *this;
  }

  size_t size() const { return size_; }             // the image's bytes: bytes().size()
  size_t file_size() const { return map_.size(); }  // the memory it holds, padding included
  std::span<uint8_t> bytes() { return map_.bytes().first(size_); }

  // Unmaps the daemon's writable mapping (the kernel refuses F_SEAL_WRITE while one exists: EBUSY),
  // then seals with kFrameSeals and hands over the fd. Once this returns nothing, the daemon
  // included, can change the bytes, so the client sees exactly what was written before the call.
  // The object is empty afterwards, whatever the outcome.
  Result<UniqueFd> seal();

 private:
  WritableMemfd(UniqueFd fd, MappedRegion map, size_t size) : fd_(std::move(fd)), map_(std::move(map)), size_(size) {}
  UniqueFd fd_;
  MappedRegion map_;  // the whole file, padding included; empty for size 0: there is nothing to map
  size_t size_ = 0;
};

// Ready WritableMemfds for the frame sizes asked for lately, prepared by a worker thread so that
// creating, sizing and page-allocating (zeroing) a frame's memory happens while the daemon renders
// or waits, not between the readback and the send. take() never waits for the worker: when nothing
// of that size is ready it makes one itself, as it would without a pool.
//
// Bounded: one ready memfd per size, for at most `sizes` sizes (the most recently taken), and never
// more than `max_ready_bytes` prepared at once; a frame larger than that is always made on demand.
// The worker starts with the first take(), so a daemon that never serves memfd frames has no thread.
// Ready memfds are dropped when nothing has been taken for `idle_release`: a client that stopped
// asking for memfd frames leaves no shmem and no descriptor behind (the next frame is made on demand).
class MemfdPool {
 public:
  struct Options {
    const char* name = "envmapd-frame";  // shows in /proc/PID/fd, the daemon's and the client's
    size_t sizes = 2;                    // e.g. two clients at different resolutions
    size_t max_ready_bytes = size_t{64} << 20;
    std::chrono::milliseconds idle_release{2000};
  };
  struct Stats {
    uint64_t ready_hits = 0;  // take() found a prepared memfd
    uint64_t made_now = 0;    // take() made one itself
  };

  MemfdPool() : MemfdPool(Options{}) {}
  explicit MemfdPool(Options options) : options_(options) {}
  ~MemfdPool();  // stops and joins the worker; prepared memfds are closed
  MemfdPool(const MemfdPool&) = delete;
  MemfdPool& operator=(const MemfdPool&) = delete;

  // A writable memfd of exactly `size` bytes; the worker then prepares the next one of that size.
  Result<WritableMemfd> take(size_t size);

  Stats stats() const;
  // Whether a memfd of `size` bytes is prepared now (tests wait on this).
  bool ready(size_t size) const;

 private:
  void start_worker();
  void run_worker(std::stop_token stop);
  // The size the worker should prepare next, or 0 for none (the caller holds mutex_).
  size_t next_to_prepare() const;
  size_t ready_bytes() const;

  Options options_;
  mutable std::mutex mutex_;
  std::condition_variable_any wake_;
  std::vector<size_t> wanted_;        // the sizes to keep ready, most recently taken last
  std::vector<WritableMemfd> ready_;  // at most one per wanted size
  std::chrono::steady_clock::time_point last_take_{};
  bool worker_failed_ = false;  // the last preparation failed: retry after the next take()
  Stats stats_;
  std::jthread worker_;  // last member: joined before the state above is destroyed
};

}  // namespace envmap::server
