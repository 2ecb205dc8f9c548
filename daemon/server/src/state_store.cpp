// The saved state's reader and writer thread (state_store.h).
#include "server/state_store.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include "common/log.h"

namespace envmap::server {

StateStore::StateStore(Options options, MemoryBudget& budget) : options_(std::move(options)), budget_(budget) {
  if (::mkdir(options_.directory.c_str(), 0750) != 0 && errno != EEXIST)
    log_warning("state: cannot create " + options_.directory + ": " + std::strerror(errno) +
                "; the scene will not survive a restart until it can be written");
}

StateStore::~StateStore() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (writer_.joinable()) writer_.join();
}

std::optional<StateRecord> StateStore::load() {
  const std::string file = path();
  ::unlink((file + ".tmp").c_str());  // a write a crash interrupted: the file itself is still whole
  // The file is at most what the daemon could hold; reading it is paid for like any other work.
  const uint64_t ceiling = budget_.snapshot().total / 2;
  Result<std::optional<std::vector<uint8_t>>> bytes = read_whole_file(file, ceiling);
  if (!bytes) {
    log_warning("state: " + bytes.error().message + "; starting on the configured scene");
    return std::nullopt;
  }
  if (!bytes.value()) {
    log_info("state: no saved scene in " + options_.directory + "; starting on the configured scene");
    return std::nullopt;
  }
  Reservation reading = budget_.reserve_anyway(MemoryUse::Work, bytes.value()->size());
  Result<StateRecord> record = decode_state(*bytes.value());
  if (!record) {
    const std::string aside = options_.directory + "/" + kRejectedName;
    const bool moved = ::rename(file.c_str(), aside.c_str()) == 0;
    log_warning("state: " + file + " rejected: " + record.error().message + "; " +
                (moved ? "moved to " + aside : std::string("could not move it aside: ") + std::strerror(errno)) +
                "; starting on the configured scene");
    std::lock_guard lock(mutex_);
    ++counters_.rejected_files;
    return std::nullopt;
  }
  log_info("state: read " + format_bytes(bytes.value()->size()) + " from " + file);
  return std::move(record.value());
}

void StateStore::start(StateRecord restored) {
  {
    std::lock_guard lock(mutex_);
    record_ = std::move(restored);
  }
  writer_ = std::thread([this] { run(); });
}

void StateStore::update(const std::function<void(StateRecord&)>& change) {
  {
    std::lock_guard lock(mutex_);
    change(record_);
    ++generation_;
  }
  changed_.notify_all();
}

bool StateStore::flush(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  const uint64_t wanted = generation_;
  return written_.wait_for(lock, timeout, [&] { return attempted_ >= wanted; });
}

StateStore::Counters StateStore::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

void StateStore::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stopping_ || generation_ > attempted_; });
    if (generation_ == attempted_) return;  // stopping, nothing pending
    // Coalesce: later changes within the interval go into the same write (not when stopping).
    if (!stopping_) changed_.wait_for(lock, options_.coalesce, [&] { return stopping_; });
    const StateRecord snapshot = record_;  // shared pieces: cheap to copy
    const uint64_t generation = generation_;
    lock.unlock();
    const bool ok = write(snapshot);
    lock.lock();
    attempted_ = generation;
    written_.notify_all();
    if (!ok && !stopping_ && generation_ == generation) {
      // Retry the same record later, unless a change comes first (it will be written then).
      changed_.wait_for(lock, options_.retry_interval, [&] { return stopping_ || generation_ > generation; });
      if (generation_ == generation && !stopping_) attempted_ = generation - 1;
    }
  }
}

bool StateStore::write(const StateRecord& record) {
  const uint64_t size = encoded_state_bytes(record);
  Reservation memory = budget_.try_reserve(MemoryUse::Work, size);
  Status s = ok_status();
  if (memory.empty()) {
    s = Error{budget_.refusal("writing the state", size)};
  } else {
    const std::vector<uint8_t> bytes = encode_state(record);
    s = write_file_atomically(options_.directory, kFileName, bytes, options_.hook);
  }
  std::lock_guard lock(mutex_);
  if (!s) {
    ++counters_.failures;
    if (!failing_)
      log_warning("state: not saved (" + s.error().message +
                  "); the daemon keeps serving, and retries; a restart now would show the last saved scene");
    failing_ = true;
    return false;
  }
  if (failing_) log_info("state: saved again (" + format_bytes(size) + ")");
  failing_ = false;
  ++counters_.writes;
  counters_.last_bytes = size;
  return true;
}

}  // namespace envmap::server
