// The saved state under faults: SIGKILL at random instants of a write and exactly between its steps
// (after each restart the file is exactly the old state or the new one), a full disk and a read-only
// one (the old file stays, the store says so and goes on), and files that start-up must reject
// (corrupt, truncated, a newer format: moved aside, never a crash).
#include "server/state_store.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "temp_dir.h"

namespace envmap::server {
namespace {

// A record whose environment is `bytes` long and filled with `fill`: two of them differ everywhere.
StateRecord record_of(uint8_t fill, size_t bytes, uint32_t pose) {
  StateRecord r;
  r.environment = WireRequest{2, std::make_shared<const std::vector<uint8_t>>(bytes, fill)};
  r.pose_index = pose;
  return r;
}

std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_raw(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The store's options for `dir` (members set one by one: designated initialisers would have to name
// the fault hook too).
StateStore::Options options(const std::string& dir, std::chrono::milliseconds coalesce = std::chrono::milliseconds(100),
                            std::chrono::milliseconds retry = std::chrono::milliseconds(5000)) {
  StateStore::Options o;
  o.directory = dir;
  o.coalesce = coalesce;
  o.retry_interval = retry;
  return o;
}

// What a restarted daemon reads: the store's load(), which also clears a crash's temporary file.
std::optional<std::vector<uint8_t>> restart_and_read(const std::string& dir) {
  MemoryBudget budget(uint64_t{64} << 20);
  StateStore store(options(dir), budget);
  std::optional<StateRecord> r = store.load();
  EXPECT_FALSE(std::filesystem::exists(dir + "/scene.state.tmp")) << "load removes a crash's temporary file";
  if (!r) return std::nullopt;
  return encode_state(*r);
}

// A child that writes A and B in turn, forever, as the store's writer does (the same function).
[[noreturn]] void write_forever(const std::string& dir, const std::vector<uint8_t>& a, const std::vector<uint8_t>& b,
                                const AtomicWriteHook& hook) {
  for (uint64_t i = 0;; ++i) (void)write_file_atomically(dir, StateStore::kFileName, (i % 2) ? a : b, hook);
}

pid_t fork_child(const std::function<void()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    body();
    ::_exit(0);
  }
  return pid;
}

void kill_and_reap(pid_t pid) {
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

TEST(StateStoreFaults, SigkillAtRandomInstantsLeavesTheOldOrTheNewState) {
  envmap::test::TempDir dir;
  const std::vector<uint8_t> a = encode_state(record_of(0xAA, 16 << 10, 1));
  const std::vector<uint8_t> b = encode_state(record_of(0x55, 16 << 10, 2));
  ASSERT_TRUE(write_file_atomically(dir.path(), StateStore::kFileName, a));
  std::mt19937 random(28);
  std::uniform_int_distribution<int> delay_us(0, 2500);
  constexpr int kTrials = 200;
  int old_or_new = 0, saw_a = 0, saw_b = 0;
  for (int t = 0; t < kTrials; ++t) {
    const pid_t pid = fork_child([&] { write_forever(dir.path(), a, b, {}); });
    ASSERT_GT(pid, 0);
    ::usleep(static_cast<useconds_t>(delay_us(random)));
    kill_and_reap(pid);
    std::optional<std::vector<uint8_t>> now = restart_and_read(dir.path());
    ASSERT_TRUE(now.has_value()) << "trial " << t << ": the state file was lost or torn";
    if (*now == a) ++saw_a;
    if (*now == b) ++saw_b;
    if (*now == a || *now == b) ++old_or_new;
  }
  EXPECT_EQ(old_or_new, kTrials);
  std::printf("[ figures ] %d SIGKILL trials at random instants: %d left state A, %d state B, 0 torn\n", kTrials, saw_a,
              saw_b);
}

// The child kills itself right after `step` of its first write of B: before the rename the file must
// still be A, from the rename on it must be B, exactly.
TEST(StateStoreFaults, SigkillBetweenEveryStepLeavesExactlyTheExpectedState) {
  envmap::test::TempDir dir;
  const std::vector<uint8_t> a = encode_state(record_of(0xAA, 16 << 10, 1));
  const std::vector<uint8_t> b = encode_state(record_of(0x55, 16 << 10, 2));
  int trials = 0;
  for (AtomicWriteStep step : {AtomicWriteStep::Opened, AtomicWriteStep::Written, AtomicWriteStep::Synced,
                               AtomicWriteStep::Renamed, AtomicWriteStep::DirectorySynced}) {
    for (int repeat = 0; repeat < 4; ++repeat, ++trials) {
      ASSERT_TRUE(write_file_atomically(dir.path(), StateStore::kFileName, a));
      const pid_t pid = fork_child([&] {
        (void)write_file_atomically(dir.path(), StateStore::kFileName, b, [step](AtomicWriteStep s) {
          if (s == step) ::raise(SIGKILL);
        });
      });
      ASSERT_GT(pid, 0);
      int status = 0;
      ::waitpid(pid, &status, 0);
      ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
      std::optional<std::vector<uint8_t>> now = restart_and_read(dir.path());
      ASSERT_TRUE(now.has_value());
      const bool renamed = step == AtomicWriteStep::Renamed || step == AtomicWriteStep::DirectorySynced;
      EXPECT_EQ(*now, renamed ? b : a) << "killed after step " << static_cast<int>(step);
    }
  }
  std::printf("[ figures ] %d SIGKILL trials between the write's steps, each the expected state\n", trials);
}

TEST(StateStoreFaults, ACorruptFileIsMovedAsideAndStartUpGoesOn) {
  envmap::test::TempDir dir;
  std::vector<uint8_t> bytes = encode_state(record_of(0x11, 4096, 1));
  bytes[bytes.size() / 2] ^= 0x40;
  write_raw(dir.file("scene.state"), bytes);
  MemoryBudget budget(uint64_t{64} << 20);
  StateStore store(options(dir.path()), budget);
  EXPECT_FALSE(store.load().has_value());
  EXPECT_EQ(store.counters().rejected_files, 1u);
  EXPECT_FALSE(std::filesystem::exists(dir.file("scene.state")));
  EXPECT_EQ(read_file(dir.file("scene.state.rejected")), bytes) << "moved aside as it was, for a person to look at";
  EXPECT_FALSE(store.load().has_value()) << "the next start finds no file: no loop";
}

TEST(StateStoreFaults, ATruncatedFileIsMovedAside) {
  envmap::test::TempDir dir;
  std::vector<uint8_t> bytes = encode_state(record_of(0x11, 4096, 1));
  bytes.erase(bytes.end() - 100, bytes.end());
  write_raw(dir.file("scene.state"), bytes);
  MemoryBudget budget(uint64_t{64} << 20);
  StateStore store(options(dir.path()), budget);
  EXPECT_FALSE(store.load().has_value());
  EXPECT_TRUE(std::filesystem::exists(dir.file("scene.state.rejected")));
}

TEST(StateStoreFaults, AFileOfANewerFormatIsMovedAside) {
  envmap::test::TempDir dir;
  std::vector<uint8_t> bytes = encode_state(record_of(0x11, 4096, 1));
  const uint32_t newer = kStateFormatVersion + 1;
  for (int i = 0; i < 4; ++i) bytes[8 + static_cast<size_t>(i)] = static_cast<uint8_t>(newer >> (8 * i));
  const uint32_t crc = crc32(std::span<const uint8_t>(bytes).first(28));
  for (int i = 0; i < 4; ++i) bytes[28 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
  write_raw(dir.file("scene.state"), bytes);
  MemoryBudget budget(uint64_t{64} << 20);
  StateStore store(options(dir.path()), budget);
  EXPECT_FALSE(store.load().has_value());
  EXPECT_EQ(read_file(dir.file("scene.state.rejected")), bytes);
}

TEST(StateStoreFaults, TheWriterCoalescesAndRestoresWhatItWrote) {
  envmap::test::TempDir dir;
  MemoryBudget budget(uint64_t{64} << 20);
  {
    StateStore store(options(dir.path(), std::chrono::milliseconds(200)), budget);
    store.start();
    for (uint32_t pose = 1; pose <= 50; ++pose) store.update([pose](StateRecord& r) { r.pose_index = pose; });
    ASSERT_TRUE(store.flush(std::chrono::seconds(10)));
    EXPECT_LT(store.counters().writes, 50u) << "a burst of changes is written fewer times than it has changes";
    store.update([](StateRecord& r) { r.scene_index = 3; });
  }  // the destructor writes what is pending
  EXPECT_EQ(budget.snapshot().used, 0u) << "the write's reservation went back";
  std::optional<std::vector<uint8_t>> now = restart_and_read(dir.path());
  ASSERT_TRUE(now.has_value());
  Result<StateRecord> r = decode_state(*now);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->pose_index, 50u);
  EXPECT_EQ(r->scene_index, 3u);
}

TEST(StateStoreFaults, AWriteTheBudgetCannotHoldIsRefusedAndTheOldFileStays) {
  envmap::test::TempDir dir;
  MemoryBudget budget(uint64_t{1} << 20);
  StateStore store(options(dir.path(), std::chrono::milliseconds(1)), budget);
  store.start();
  store.update([](StateRecord& r) { r = record_of(0x22, 1024, 1); });
  ASSERT_TRUE(store.flush(std::chrono::seconds(10)));
  const std::vector<uint8_t> before = read_file(dir.file("scene.state"));
  store.update([](StateRecord& r) { r = record_of(0x33, 2 << 20, 2); });  // twice the budget
  ASSERT_TRUE(store.flush(std::chrono::seconds(10)));
  EXPECT_EQ(store.counters().failures, 1u);
  EXPECT_EQ(read_file(dir.file("scene.state")), before);
}

// A 64 KiB tmpfs is the state directory: mounting needs root (CI runs as root).
class TinyTmpfs {
 public:
  explicit TinyTmpfs(const std::string& at) : at_(at) {
    mounted_ = ::mount("tmpfs", at.c_str(), "tmpfs", 0, "size=64k") == 0;
    if (!mounted_) why_ = std::strerror(errno);
  }
  ~TinyTmpfs() {
    if (mounted_) ::umount2(at_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& why() const { return why_; }
  bool remount_read_only() { return ::mount("tmpfs", at_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, "size=64k") == 0; }

 private:
  std::string at_;
  bool mounted_ = false;
  std::string why_;
};

TEST(StateStoreFaults, AFullDiskAndAReadOnlyOneKeepTheOldStateAndTheStoreGoesOn) {
  envmap::test::TempDir dir;
  TinyTmpfs fs(dir.path());
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << "): needs root";
  MemoryBudget budget(uint64_t{64} << 20);
  StateStore store(options(dir.path(), std::chrono::milliseconds(1), std::chrono::milliseconds(50)), budget);
  store.start();
  store.update([](StateRecord& r) { r = record_of(0x44, 8 << 10, 1); });
  ASSERT_TRUE(store.flush(std::chrono::seconds(10)));
  const std::vector<uint8_t> small = read_file(dir.file("scene.state"));
  ASSERT_FALSE(small.empty());

  store.update([](StateRecord& r) { r = record_of(0x45, 80 << 10, 2); });  // more than the disk holds
  ASSERT_TRUE(store.flush(std::chrono::seconds(10)));
  EXPECT_GE(store.counters().failures, 1u);
  EXPECT_EQ(read_file(dir.file("scene.state")), small) << "the full disk kept the old state";
  EXPECT_FALSE(std::filesystem::exists(dir.file("scene.state.tmp"))) << "and its space: the temporary file went";

  store.update([](StateRecord& r) { r = record_of(0x46, 4 << 10, 3); });  // fits again
  ASSERT_TRUE(store.flush(std::chrono::seconds(10)));
  Result<StateRecord> now = decode_state(read_file(dir.file("scene.state")));
  ASSERT_TRUE(now);
  EXPECT_EQ(now->pose_index, 3u) << "the store goes on writing once there is room";

  ASSERT_TRUE(fs.remount_read_only()) << std::strerror(errno);
  const uint64_t failures = store.counters().failures;
  store.update([](StateRecord& r) { r = record_of(0x47, 1 << 10, 4); });
  ASSERT_TRUE(store.flush(std::chrono::seconds(10)));
  EXPECT_GT(store.counters().failures, failures);
  now = decode_state(read_file(dir.file("scene.state")));
  ASSERT_TRUE(now);
  EXPECT_EQ(now->pose_index, 3u) << "a read-only directory keeps the last state written";
}

}  // namespace
}  // namespace envmap::server
