#include "server/memfd.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "text_file.h"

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

// The daemon's writer fills the mapping; once sealed, the fd holds those bytes and refuses every change.
TEST(Memfd, NoticesSharedMemoryWithoutHugePages) {
  const std::string path = ::testing::TempDir() + "shmem_enabled";
  auto notice_for = [&](const char* contents) {
    std::ofstream(path) << contents;
    return small_pages_notice(path.c_str());
  };
  // The kernel's format: every choice, the current one in brackets.
  const std::optional<std::string> never = notice_for("always within_size advise [never] deny force\n");
  ASSERT_TRUE(never);
  EXPECT_NE(never->find("\"never\""), std::string::npos) << *never;
  EXPECT_NE(never->find("envmapd-hugepages.conf"), std::string::npos) << *never;
  EXPECT_TRUE(notice_for("always within_size advise never [deny] force\n"));
  EXPECT_FALSE(notice_for("always within_size [advise] never deny force\n"));
  EXPECT_FALSE(notice_for("[always] within_size advise never deny force\n"));
  EXPECT_FALSE(notice_for("garbage\n"));
  EXPECT_FALSE(small_pages_notice((path + ".missing").c_str()));
}

TEST(WritableMemfd, SealsWhatWasWrittenIntoItsMapping) {
  constexpr size_t kSize = 3 * 4096 + 123;  // not a whole number of pages
  Result<WritableMemfd> w = WritableMemfd::create("frame", kSize);
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_EQ(w->size(), kSize);
  std::span<uint8_t> bytes = w->bytes();
  ASSERT_EQ(bytes.size(), kSize);
  for (size_t i = 0; i < kSize; ++i) EXPECT_EQ(bytes[i], 0) << "fresh memory reads as zeros";
  for (size_t i = 0; i < kSize; ++i) bytes[i] = static_cast<uint8_t>(i * 7 + 1);

  Result<UniqueFd> fd = w->seal();
  ASSERT_TRUE(fd) << fd.error().message;
  EXPECT_EQ(w->size(), 0u) << "the writer's view is gone";
  EXPECT_EQ(memfd_seals(fd->get()), static_cast<int>(kFrameSeals));
  EXPECT_TRUE(::fcntl(fd->get(), F_GETFD) & FD_CLOEXEC);
  struct stat st {};
  ASSERT_EQ(::fstat(fd->get(), &st), 0);
  EXPECT_EQ(static_cast<size_t>(st.st_size), kSize);
  void* map = ::mmap(nullptr, kSize, PROT_READ, MAP_SHARED, fd->get(), 0);
  ASSERT_NE(map, MAP_FAILED);
  const auto* seen = static_cast<const uint8_t*>(map);
  for (size_t i = 0; i < kSize; ++i) ASSERT_EQ(seen[i], static_cast<uint8_t>(i * 7 + 1)) << "byte " << i;
  ::munmap(map, kSize);
  const uint8_t byte = 0;
  EXPECT_EQ(::pwrite(fd->get(), &byte, 1, 0), -1);
  EXPECT_EQ(::mmap(nullptr, kSize, PROT_READ | PROT_WRITE, MAP_SHARED, fd->get(), 0), MAP_FAILED);

  Result<UniqueFd> again = w->seal();
  EXPECT_FALSE(again) << "a handed-over memfd cannot be sealed twice";
}

TEST(Memfd, PadsToWholeHugePagesWhenThatAddsAtMostAnEighth) {
  constexpr size_t kHuge = size_t{2} << 20;
  EXPECT_EQ(padded_memfd_size(1920 * 1080 * 4, kHuge), 4 * kHuge) << "1080p: 94 KB more for four whole pages";
  EXPECT_EQ(padded_memfd_size(3840 * 2160 * 4, kHuge), 16 * kHuge) << "4K: 0.4 MB more";
  EXPECT_EQ(padded_memfd_size(512 * 512 * 4, kHuge), size_t{512 * 512 * 4}) << "1 MiB would double";
  EXPECT_EQ(padded_memfd_size(1280 * 720 * 4, kHuge), size_t{1280 * 720 * 4}) << "720p would grow by 14 %";
  EXPECT_EQ(padded_memfd_size(3 * kHuge, kHuge), 3 * kHuge) << "already whole";
  EXPECT_EQ(padded_memfd_size(4 * kHuge + 1, kHuge), 4 * kHuge + 1) << "a fifth page would add a quarter";
  EXPECT_EQ(padded_memfd_size(8 * kHuge + 1, kHuge), 9 * kHuge) << "a ninth page adds just under an eighth";
  EXPECT_EQ(padded_memfd_size(1920 * 1080 * 4, 0), size_t{1920 * 1080 * 4}) << "no huge pages: no padding";
  EXPECT_EQ(padded_memfd_size(0, kHuge), 0u);
  EXPECT_EQ(padded_memfd_size(SIZE_MAX - 5, kHuge), SIZE_MAX - 5) << "no overflow";
  // This process's huge-page size, read here from sysfs apart from memfd.cpp's reading: 0 where
  // shmem_enabled selects never or deny (or cannot be read), else the PMD size; and frames use it.
  const std::string enabled = test::read_text_file("/sys/kernel/mm/transparent_hugepage/shmem_enabled");
  const bool refused =
      enabled.empty() || enabled.find("[never]") != std::string::npos || enabled.find("[deny]") != std::string::npos;
  const size_t pmd = static_cast<size_t>(
      std::strtoull(test::read_text_file("/sys/kernel/mm/transparent_hugepage/hpage_pmd_size").c_str(), nullptr, 10));
  EXPECT_EQ(shmem_huge_page_size(), refused ? 0 : pmd) << enabled;
  const size_t frame = 1920 * 1080 * 4;
  EXPECT_EQ(frame_memfd_size(frame), padded_memfd_size(frame, refused ? 0 : pmd));
}

// The padding is the writer's and the file's, never the image's: bytes() is the image, the file is
// longer, its tail reads as zeros, and the seals are the same.
TEST(WritableMemfd, APaddedFileHoldsTheImageAtItsStart) {
  constexpr size_t kSize = 5 * 4096 + 17, kFile = 8 * 4096;
  Result<WritableMemfd> w = WritableMemfd::create("frame", kSize, kFile);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(w->size(), kSize);
  EXPECT_EQ(w->file_size(), kFile);
  ASSERT_EQ(w->bytes().size(), kSize);
  for (size_t i = 0; i < kSize; ++i) w->bytes()[i] = static_cast<uint8_t>(i * 13 + 5);
  Result<UniqueFd> fd = w->seal();
  ASSERT_TRUE(fd) << fd.error().message;
  EXPECT_EQ(memfd_seals(fd->get()), static_cast<int>(kFrameSeals));
  struct stat st {};
  ASSERT_EQ(::fstat(fd->get(), &st), 0);
  EXPECT_EQ(static_cast<size_t>(st.st_size), kFile);
  void* map = ::mmap(nullptr, kFile, PROT_READ, MAP_SHARED, fd->get(), 0);
  ASSERT_NE(map, MAP_FAILED);
  const auto* seen = static_cast<const uint8_t*>(map);
  for (size_t i = 0; i < kSize; ++i) ASSERT_EQ(seen[i], static_cast<uint8_t>(i * 13 + 5)) << "byte " << i;
  for (size_t i = kSize; i < kFile; ++i) ASSERT_EQ(seen[i], 0) << "padding byte " << i;
  ::munmap(map, kFile);

  // A file size below the image is no file size: the image always fits.
  Result<WritableMemfd> small = WritableMemfd::create("frame", kSize, 1);
  ASSERT_TRUE(small) << small.error().message;
  EXPECT_EQ(small->file_size(), kSize);
  // A moved-from writer is empty, not a view of memory it no longer has.
  WritableMemfd moved = std::move(small.value());
  EXPECT_EQ(small->size(), 0u);
  EXPECT_TRUE(small->bytes().empty());
  EXPECT_EQ(moved.size(), kSize);
}

TEST(WritableMemfd, AnEmptyFrameSealsToAnEmptyFile) {
  Result<WritableMemfd> w = WritableMemfd::create("empty", 0);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_TRUE(w->bytes().empty());
  Result<UniqueFd> fd = w->seal();
  ASSERT_TRUE(fd) << fd.error().message;
  EXPECT_EQ(memfd_seals(fd->get()), static_cast<int>(kFrameSeals));
}

// Waits (bounded) for the pool's worker to have a memfd of `size` ready.
bool wait_ready(const MemfdPool& pool, size_t size) {
  for (int i = 0; i < 500; ++i) {
    if (pool.ready(size)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Long enough that the idle release never happens in a test that does not ask for it.
constexpr std::chrono::milliseconds kNeverIdle = std::chrono::hours(1);

TEST(MemfdPool, PreparesTheNextMemfdOfTheSizeLastTaken) {
  MemfdPool pool(MemfdPool::Options{.idle_release = kNeverIdle});
  constexpr size_t kSize = 1920 * 1080 * 4;
  EXPECT_FALSE(pool.ready(kSize));
  Result<WritableMemfd> first = pool.take(kSize);  // nothing prepared yet: made on the spot
  ASSERT_TRUE(first) << first.error().message;
  EXPECT_EQ(first->size(), kSize);
  EXPECT_EQ(pool.stats().made_now, 1u);
  ASSERT_TRUE(wait_ready(pool, kSize)) << "the worker prepares one after a take";

  Result<WritableMemfd> second = pool.take(kSize);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(pool.stats().ready_hits, 1u);
  ASSERT_EQ(second->size(), kSize);
  // A prepared memfd is as good as a fresh one: zeroed, writable, sealable.
  std::span<uint8_t> bytes = second->bytes();
  EXPECT_EQ(bytes.front(), 0);
  EXPECT_EQ(bytes.back(), 0);
  bytes.front() = 1;
  bytes.back() = 2;
  Result<UniqueFd> fd = second->seal();
  ASSERT_TRUE(fd) << fd.error().message;
  EXPECT_EQ(memfd_seals(fd->get()), static_cast<int>(kFrameSeals));
  uint8_t last = 0;
  ASSERT_EQ(::pread(fd->get(), &last, 1, static_cast<off_t>(kSize - 1)), 1);
  EXPECT_EQ(last, 2);
}

TEST(MemfdPool, KeepsOnlyTheMostRecentSizesAndItsByteBudget) {
  MemfdPool pool(
      MemfdPool::Options{.name = "test", .sizes = 2, .max_ready_bytes = 1 << 20, .idle_release = kNeverIdle});
  constexpr size_t kA = 64 << 10, kB = 128 << 10, kC = 256 << 10, kHuge = 2 << 20;
  ASSERT_TRUE(pool.take(kA));
  ASSERT_TRUE(wait_ready(pool, kA));
  ASSERT_TRUE(pool.take(kB));
  ASSERT_TRUE(pool.take(kC));  // A falls off the two most recent sizes: its ready memfd is dropped
  EXPECT_FALSE(pool.ready(kA));
  ASSERT_TRUE(wait_ready(pool, kB));
  ASSERT_TRUE(wait_ready(pool, kC));
  EXPECT_FALSE(pool.ready(kA));

  // Larger than the budget: always made on demand, never prepared.
  ASSERT_TRUE(pool.take(kHuge));
  ASSERT_TRUE(pool.take(kC));
  ASSERT_TRUE(wait_ready(pool, kC));
  EXPECT_FALSE(pool.ready(kHuge));
  EXPECT_EQ(pool.stats().made_now, 4u);  // A, B, C the first time, and the huge one
}

TEST(MemfdPool, GivesPreparedMemoryBackWhenIdle) {
  MemfdPool pool(MemfdPool::Options{.name = "test", .idle_release = std::chrono::milliseconds(50)});
  constexpr size_t kSize = 256 << 10;
  ASSERT_TRUE(pool.take(kSize));
  ASSERT_TRUE(wait_ready(pool, kSize));
  bool released = false;
  for (int i = 0; i < 500 && !released; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    released = !pool.ready(kSize);
  }
  EXPECT_TRUE(released) << "the ready memfd outlived the idle release";
  // Nor is it prepared again by itself; the next take makes one and the pool prepares again.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(pool.ready(kSize));
  ASSERT_TRUE(pool.take(kSize));
  EXPECT_TRUE(wait_ready(pool, kSize));
}

TEST(MemfdPool, StopsItsWorkerWhenDestroyed) {
  for (int i = 0; i < 20; ++i) {  // destroyed while the worker may be preparing: no hang, no leak
    MemfdPool pool;
    ASSERT_TRUE(pool.take(size_t{1} << 20));
  }
}

}  // namespace
}  // namespace envmap::server
