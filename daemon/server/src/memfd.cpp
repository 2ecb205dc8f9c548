#include "server/memfd.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace envmap::server {

static_assert(kFrameSeals == (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL));

Result<UniqueFd> make_sealed_memfd(const char* name, std::span<const uint8_t> bytes) {
  UniqueFd fd(::memfd_create(name, MFD_CLOEXEC | MFD_ALLOW_SEALING));
  if (!fd) return Error{std::string("memfd_create: ") + std::strerror(errno)};
  if (::ftruncate(fd.get(), static_cast<off_t>(bytes.size())) != 0) return Error{std::string("memfd ftruncate: ") + std::strerror(errno)};
  // pwrite rather than a shared mapping: F_SEAL_WRITE is refused while a writable mapping exists.
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::pwrite(fd.get(), bytes.data() + done, bytes.size() - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Error{std::string("memfd write: ") + std::strerror(errno)};
    done += static_cast<size_t>(n);
  }
  if (::fcntl(fd.get(), F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL) != 0)
    return Error{std::string("memfd F_ADD_SEALS: ") + std::strerror(errno)};
  return fd;
}

int memfd_seals(int fd) { return ::fcntl(fd, F_GET_SEALS); }

}  // namespace envmap::server
