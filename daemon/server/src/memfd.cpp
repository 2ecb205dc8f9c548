#include "server/memfd.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>

namespace envmap::server {

static_assert(kFrameSeals == (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL));

namespace {

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

Result<UniqueFd> sized_memfd(const char* name, size_t size) {
  UniqueFd fd(::memfd_create(name, MFD_CLOEXEC | MFD_ALLOW_SEALING));
  if (!fd) return Error{errno_text("memfd_create")};
  if (::ftruncate(fd.get(), static_cast<off_t>(size)) != 0) return Error{errno_text("memfd ftruncate")};
  return fd;
}

Status add_frame_seals(int fd) {
  if (::fcntl(fd, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL) != 0)
    return Error{errno_text("memfd F_ADD_SEALS")};
  return ok_status();
}

}  // namespace

Result<UniqueFd> make_sealed_memfd(const char* name, std::span<const uint8_t> bytes) {
  Result<UniqueFd> fd = sized_memfd(name, bytes.size());
  if (!fd) return fd.error();
  // pwrite rather than a shared mapping: a small image (a PNG) does not pay for a map and unmap.
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::pwrite(fd->get(), bytes.data() + done, bytes.size() - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Error{errno_text("memfd write")};
    done += static_cast<size_t>(n);
  }
  if (Status s = add_frame_seals(fd->get()); !s) return s.error();
  return fd;
}

int memfd_seals(int fd) { return ::fcntl(fd, F_GET_SEALS); }

namespace {

// The first line of a sysfs file, or "" when it cannot be read.
std::string first_line(const char* path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return {};
  return line;
}

// The setting a sysfs choice file selects: "never" from "always advise [never]", "" when none is.
std::string selected_choice(const std::string& line) {
  const size_t open = line.find('['), close = line.find(']');
  if (open == std::string::npos || close == std::string::npos || close < open) return {};
  return line.substr(open + 1, close - open - 1);
}

bool refuses_huge_pages(const std::string& choice) { return choice == "never" || choice == "deny"; }

}  // namespace

std::optional<std::string> small_pages_notice(const char* shmem_enabled) {
  const std::string chosen = selected_choice(first_line(shmem_enabled));
  if (!refuses_huge_pages(chosen)) return std::nullopt;  // also "": unreadable, a kernel without THP
  return "memfd frames use 4 KiB pages (" + std::string(shmem_enabled) + " is \"" + chosen +
         "\"): sealing a 1080p frame unmaps about 2000 page-table entries instead of 4; \"advise\" "
         "(the package's /usr/lib/tmpfiles.d/envmapd-hugepages.conf) gives it 2 MiB pages";
}

size_t shmem_huge_page_size() {
  static const size_t size = [] {
    const std::string chosen = selected_choice(first_line("/sys/kernel/mm/transparent_hugepage/shmem_enabled"));
    if (chosen.empty() || refuses_huge_pages(chosen)) return size_t{0};
    const std::string pmd = first_line("/sys/kernel/mm/transparent_hugepage/hpage_pmd_size");
    char* end = nullptr;
    const unsigned long long bytes = std::strtoull(pmd.c_str(), &end, 10);
    const bool power_of_two = bytes != 0 && (bytes & (bytes - 1)) == 0;
    return end != pmd.c_str() && power_of_two ? static_cast<size_t>(bytes) : size_t{0};
  }();
  return size;
}

size_t padded_memfd_size(size_t image_bytes, size_t huge_page) {
  if (huge_page == 0 || image_bytes == 0) return image_bytes;
  const size_t rest = image_bytes % huge_page;
  if (rest == 0) return image_bytes;
  const size_t padding = huge_page - rest;
  if (padding > image_bytes / 8 || image_bytes > SIZE_MAX - padding) return image_bytes;
  return image_bytes + padding;
}

size_t frame_memfd_size(size_t image_bytes) { return padded_memfd_size(image_bytes, shmem_huge_page_size()); }

// ---- WritableMemfd ----------------------------------------------------------------------------------

Result<WritableMemfd> WritableMemfd::create(const char* name, size_t size, size_t file_size) {
  file_size = std::max(file_size, size);
  Result<UniqueFd> fd = sized_memfd(name, file_size);
  if (!fd) return fd.error();
  if (size == 0) return WritableMemfd(std::move(fd.value()), MappedRegion(), 0);
  // The whole file is mapped, padding included: a huge page can only be mapped whole.
  void* map = ::mmap(nullptr, file_size, PROT_READ | PROT_WRITE, MAP_SHARED, fd->get(), 0);
  if (map == MAP_FAILED) return Error{errno_text("memfd mmap")};
  WritableMemfd memfd(std::move(fd.value()), MappedRegion(map, file_size), size);
  // Advice before the pages exist, both best effort (an error changes nothing but speed):
  //  * MADV_HUGEPAGE: where shmem THP is "advise" (/sys/kernel/mm/transparent_hugepage/shmem_enabled)
  //    the frame gets 2 MiB folios, which makes allocating, unmapping, the client's faults and the
  //    final free several times cheaper. With "never" (Debian's default) it is a no-op.
  //  * MADV_RANDOM: no access-recency bookkeeping for this mapping. Unmapping it is on the frame path
  //    (seal() needs it gone) and costs about half as much without marking 2025 folios accessed for
  //    LRU aging, which a frame about to be handed over and freed has no use for.
  ::madvise(map, file_size, MADV_HUGEPAGE);
  ::madvise(map, file_size, MADV_RANDOM);
  // Allocate (and zero) every page and fill the page table now, so that the frame's writer runs
  // without faults: the work that MemfdPool moves onto its worker. MADV_POPULATE_WRITE is Linux 5.14;
  // before it, a write per page does the same.
  if (::madvise(map, file_size, MADV_POPULATE_WRITE) != 0) {
    if (errno != EINVAL) return Error{errno_text("memfd MADV_POPULATE_WRITE")};  // ENOMEM and friends
    const size_t page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
    for (size_t offset = 0; offset < file_size; offset += page) memfd.map_.data()[offset] = 0;
  }
  return memfd;
}

Result<UniqueFd> WritableMemfd::seal() {
  map_.reset();
  size_ = 0;
  UniqueFd fd = std::move(fd_);
  if (!fd) return Error{"sealing a memfd that was already handed over"};
  if (Status s = add_frame_seals(fd.get()); !s) return s.error();
  return fd;
}

// ---- MemfdPool --------------------------------------------------------------------------------------

MemfdPool::~MemfdPool() {
  if (worker_.joinable()) {
    worker_.request_stop();  // wakes the wait in run_worker
    worker_.join();
  }
}

Result<WritableMemfd> MemfdPool::take(size_t size) {
  {
    std::lock_guard lock(mutex_);
    last_take_ = std::chrono::steady_clock::now();
    // This size becomes the most recent one; sizes that fall off the list lose their ready memfd.
    std::erase(wanted_, size);
    wanted_.push_back(size);
    while (wanted_.size() > std::max<size_t>(options_.sizes, 1)) wanted_.erase(wanted_.begin());
    std::erase_if(ready_, [&](const WritableMemfd& m) {
      return std::find(wanted_.begin(), wanted_.end(), m.size()) == wanted_.end();
    });
    worker_failed_ = false;
    const auto it =
        std::find_if(ready_.begin(), ready_.end(), [&](const WritableMemfd& m) { return m.size() == size; });
    if (it != ready_.end()) {
      WritableMemfd taken = std::move(*it);
      ready_.erase(it);
      ++stats_.ready_hits;
      wake_.notify_one();  // prepare the next one of this size
      return taken;
    }
    ++stats_.made_now;
    if (!worker_.joinable()) start_worker();
    wake_.notify_one();
  }
  return WritableMemfd::create(options_.name, size);
}

MemfdPool::Stats MemfdPool::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

bool MemfdPool::ready(size_t size) const {
  std::lock_guard lock(mutex_);
  return std::any_of(ready_.begin(), ready_.end(), [&](const WritableMemfd& m) { return m.size() == size; });
}

void MemfdPool::start_worker() {
  // The daemon takes SIGTERM, SIGINT and SIGHUP through a signalfd, which needs them blocked in every
  // thread: one that does not block them could be picked for delivery, and the default action of
  // SIGTERM ends the process. A new thread inherits the creator's mask, so block everything around
  // the creation (the worker handles no signal at all) and restore the caller's mask after.
  sigset_t all, previous;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &previous);
  worker_ = std::jthread([this](std::stop_token stop) { run_worker(stop); });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
}

size_t MemfdPool::ready_bytes() const {
  size_t total = 0;
  for (const WritableMemfd& m : ready_) total += m.file_size();
  return total;
}

size_t MemfdPool::next_to_prepare() const {
  if (worker_failed_) return 0;
  for (auto it = wanted_.rbegin(); it != wanted_.rend(); ++it) {  // the most recent size first
    const size_t size = *it;
    if (size == 0 ||
        frame_memfd_size(size) > options_.max_ready_bytes - std::min(options_.max_ready_bytes, ready_bytes()))
      continue;
    const bool have =
        std::any_of(ready_.begin(), ready_.end(), [&](const WritableMemfd& m) { return m.size() == size; });
    if (!have) return size;
  }
  return 0;
}

void MemfdPool::run_worker(std::stop_token stop) {
  std::unique_lock lock(mutex_);
  for (;;) {
    const auto work = [&] { return next_to_prepare() != 0; };
    if (ready_.empty()) {
      wake_.wait(lock, stop, work);
    } else if (!wake_.wait_until(lock, stop, last_take_ + options_.idle_release, work) && !stop.stop_requested() &&
               std::chrono::steady_clock::now() >= last_take_ + options_.idle_release) {
      // Idle: give the prepared memory back. Forgetting the sizes stops the worker from preparing
      // them again until a take() asks; the memfds are unmapped and closed outside the lock.
      std::vector<WritableMemfd> idle = std::move(ready_);
      ready_.clear();
      wanted_.clear();
      lock.unlock();
      idle.clear();
      lock.lock();
      continue;
    }
    if (stop.stop_requested()) return;
    if (!work()) continue;
    const size_t size = next_to_prepare();
    // Unlocked while the kernel allocates: take() goes on meanwhile (and makes its own on a miss).
    lock.unlock();
    Result<WritableMemfd> made = WritableMemfd::create(options_.name, size);
    lock.lock();
    if (!made) {
      // Out of memory or descriptors: take() makes its own and reports any error; try again then.
      worker_failed_ = true;
      continue;
    }
    // Kept only if still wanted: a take() meanwhile may have moved on to other sizes.
    if (std::find(wanted_.begin(), wanted_.end(), size) != wanted_.end()) ready_.push_back(std::move(made.value()));
  }
}

}  // namespace envmap::server
