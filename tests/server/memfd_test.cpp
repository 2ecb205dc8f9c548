#include "server/memfd.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <vector>

namespace envmap::server {
namespace {

TEST(Memfd, HoldsTheBytesAndRefusesEveryChange) {
  std::vector<uint8_t> data(123457);
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(i * 31);
  Result<UniqueFd> fd = make_sealed_memfd("frame", data);
  ASSERT_TRUE(fd) << fd.error().message;
  struct stat st {};
  ASSERT_EQ(::fstat(fd->get(), &st), 0);
  EXPECT_EQ(static_cast<size_t>(st.st_size), data.size());
  EXPECT_EQ(memfd_seals(fd->get()), static_cast<int>(kFrameSeals));
  EXPECT_TRUE(::fcntl(fd->get(), F_GETFD) & FD_CLOEXEC);

  // A reader maps it read-only and sees the bytes.
  void* map = ::mmap(nullptr, data.size(), PROT_READ, MAP_SHARED, fd->get(), 0);
  ASSERT_NE(map, MAP_FAILED);
  EXPECT_EQ(std::memcmp(map, data.data(), data.size()), 0);
  ::munmap(map, data.size());

  // Nobody can change them: writes, resizes, writable maps and new seal changes all fail.
  const uint8_t byte = 0;
  EXPECT_EQ(::pwrite(fd->get(), &byte, 1, 0), -1);
  EXPECT_NE(::ftruncate(fd->get(), 10), 0);
  EXPECT_NE(::ftruncate(fd->get(), static_cast<off_t>(data.size() * 2)), 0);
  EXPECT_EQ(::mmap(nullptr, data.size(), PROT_READ | PROT_WRITE, MAP_SHARED, fd->get(), 0), MAP_FAILED);
  EXPECT_NE(::fcntl(fd->get(), F_ADD_SEALS, F_SEAL_FUTURE_WRITE), 0);
}

TEST(Memfd, AnEmptyImageIsAnEmptySealedFile) {
  Result<UniqueFd> fd = make_sealed_memfd("empty", {});
  ASSERT_TRUE(fd) << fd.error().message;
  EXPECT_EQ(memfd_seals(fd->get()), static_cast<int>(kFrameSeals));
}

}  // namespace
}  // namespace envmap::server
