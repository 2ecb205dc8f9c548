// Atomic replacement and whole-file reads (atomic_file.h), with plain POSIX calls.
#include "server/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/unique_fd.h"

namespace envmap::server {

namespace {

Error errno_error(const std::string& what, int err) { return Error{what + ": " + std::strerror(err)}; }

Status fsync_directory(const std::string& directory) {
  UniqueFd dir(::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!dir.valid()) return errno_error("open " + directory, errno);
  if (::fsync(dir.get()) != 0) return errno_error("fsync " + directory, errno);
  return ok_status();
}

}  // namespace

Status write_file_atomically(const std::string& directory, const std::string& name, std::span<const uint8_t> bytes,
                             const AtomicWriteHook& hook) {
  const std::string final_path = directory + "/" + name;
  const std::string temp_path = final_path + ".tmp";
  const auto step = [&hook](AtomicWriteStep s) {
    if (hook) hook(s);
  };
  const auto fail = [&temp_path](const std::string& what, int err) {
    ::unlink(temp_path.c_str());
    return errno_error(what, err);
  };
  UniqueFd fd(::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600));
  if (!fd.valid()) return errno_error("create " + temp_path, errno);
  step(AtomicWriteStep::Opened);
  for (size_t at = 0; at < bytes.size();) {
    const ssize_t n = ::write(fd.get(), bytes.data() + at, bytes.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail("write " + temp_path, n < 0 ? errno : ENOSPC);
    at += static_cast<size_t>(n);
  }
  step(AtomicWriteStep::Written);
  // Data first: a rename that reached the disk before the data would leave an empty file.
  if (::fsync(fd.get()) != 0) return fail("fsync " + temp_path, errno);
  if (::close(fd.release()) != 0) return fail("close " + temp_path, errno);
  step(AtomicWriteStep::Synced);
  if (::rename(temp_path.c_str(), final_path.c_str()) != 0) return fail("rename to " + final_path, errno);
  step(AtomicWriteStep::Renamed);
  if (Status s = fsync_directory(directory); !s) return s;
  step(AtomicWriteStep::DirectorySynced);
  return ok_status();
}

Result<std::optional<std::vector<uint8_t>>> read_whole_file(const std::string& path, uint64_t max_bytes) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) {
    if (errno == ENOENT) return std::optional<std::vector<uint8_t>>{};
    return errno_error("open " + path, errno);
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return errno_error("stat " + path, errno);
  if (static_cast<uint64_t>(st.st_size) > max_bytes)
    return Error{path + " is " + std::to_string(st.st_size) + " bytes, more than the " + std::to_string(max_bytes) +
                 " a state file may have"};
  std::vector<uint8_t> out(static_cast<size_t>(st.st_size));
  for (size_t at = 0; at < out.size();) {
    const ssize_t n = ::read(fd.get(), out.data() + at, out.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno_error("read " + path, errno);
    if (n == 0) {
      out.resize(at);  // it shrank meanwhile: what is there is what is read
      break;
    }
    at += static_cast<size_t>(n);
  }
  return std::optional<std::vector<uint8_t>>(std::move(out));
}

}  // namespace envmap::server
