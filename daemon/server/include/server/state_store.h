// The daemon's saved state (--state-dir, [state] directory; systemd's StateDirectory=envmapd): what
// clients set that defines the picture (state_format.h says what), kept in DIR/scene.state so that
// a restart (the watchdog, an upgrade, a crash, a power cut) shows the same scene.
//
// Policies:
//  * Crash safety: each write replaces the file atomically (atomic_file.h), with a format version
//    and checksums (state_format.h), so a kill at any instant leaves the old state or the new one.
//  * Start-up: load() reads the file before READY=1. A file that is corrupt, truncated or of an
//    unknown (newer) format is logged with its reason and renamed to scene.state.rejected (the newest
//    rejected one is kept for a person to look at), and the daemon starts on the configured scene:
//    a bad file never makes a crash loop. A temporary file left by a crash mid-write is removed.
//  * Writes: update() changes the record under a lock from any thread (the GL thread records scene
//    and environment changes in the order it applies them; the event loop the pose and kept meshes)
//    and wakes the writer thread, which waits `coalesce` for more changes and writes the newest
//    record once: a burst of uploads is one write, and no write ever runs on the event loop. The
//    encoded file is reserved from the memory budget (Work) before it is built; when it does not fit,
//    or the disk is full, read-only or gone, a warning is logged, the daemon keeps serving, and the
//    write is retried (every retry_interval, one warning per run of failures) until it succeeds.
//  * Shutdown: the destructor writes what is still pending (SIGTERM, an upgrade's restart).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "server/atomic_file.h"
#include "server/memory_budget.h"
#include "server/state_format.h"

namespace envmap::server {

class StateStore {
 public:
  static constexpr const char* kFileName = "scene.state";
  static constexpr const char* kRejectedName = "scene.state.rejected";

  struct Options {
    std::string directory;
    std::chrono::milliseconds coalesce{100};
    std::chrono::milliseconds retry_interval{5000};
    AtomicWriteHook hook;  // fault tests: called after each step of every write
  };
  struct Counters {
    uint64_t writes = 0;          // files written
    uint64_t failures = 0;        // writes that failed (disk full, read-only, over budget)
    uint64_t last_bytes = 0;      // the size of the last file written
    uint64_t rejected_files = 0;  // files load() moved aside
  };

  // The directory is created (mode 0750) when it does not exist; `budget` outlives the store.
  StateStore(Options options, MemoryBudget& budget);
  ~StateStore();
  StateStore(const StateStore&) = delete;
  StateStore& operator=(const StateStore&) = delete;

  const std::string& directory() const { return options_.directory; }
  std::string path() const { return options_.directory + "/" + kFileName; }

  // Start-up, before start(): the saved record, or nothing (no file, or one that was rejected as
  // above, or one that could not be read: each logged).
  std::optional<StateRecord> load();
  // The record as restored, without writing it again; then the writer thread starts.
  void start(StateRecord restored = {});
  // Any thread: changes the record; the writer writes it soon.
  void update(const std::function<void(StateRecord&)>& change);
  // Waits until every change recorded so far is on disk or has failed once (tests); false on timeout.
  bool flush(std::chrono::milliseconds timeout);
  Counters counters() const;

 private:
  void run();
  bool write(const StateRecord& record);

  Options options_;
  MemoryBudget& budget_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::condition_variable written_;
  StateRecord record_;
  uint64_t generation_ = 0;  // of record_
  uint64_t attempted_ = 0;   // the generation the writer last wrote or tried to
  bool stopping_ = false;
  bool failing_ = false;  // in a run of failed writes: warned once
  Counters counters_;
  std::thread writer_;
};

}  // namespace envmap::server
