// Where heavy work runs: one thread per JobThread, running posted jobs one at a time in the order
// they were posted, and a LoopMailbox through which a job hands its result back to the event loop.
//
// The daemon has four, the GL, UV, trace and decode threads (work_queue.h; what each owns and runs:
// docs/DESIGN.md §3, "Threads"). The event loop thread only posts jobs and reads results, so
// however long a job takes, the loop keeps answering pings, accepting and reading.
//
// Progress, for the watchdog: a job may register the CancelToken it polls; the loop calls
// stalled_for() to learn how long the thread has been inside one job without a poll. A ray trace or
// a UV generation polls every millisecond or so; a GL call that never returns stops the polls, and
// the daemon then stops feeding systemd's watchdog (server.cpp, WorkQueue::workers_progressing).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/cancel.h"
#include "common/result.h"
#include "common/unique_fd.h"

namespace envmap::server {

class JobThread {
 public:
  using Job = std::function<void()>;
  using Clock = std::chrono::steady_clock;

  // Starts the thread; `name` shows in /proc (pthread_setname_np, 15 characters).
  explicit JobThread(std::string name);
  // Waits for the running job (cancel it first), discards the jobs not started, joins.
  ~JobThread();
  JobThread(const JobThread&) = delete;
  JobThread& operator=(const JobThread&) = delete;

  // Runs `job` on the thread after the jobs posted before it. `progress`, when given, is the token
  // the job polls: its polls count as progress (stalled_for).
  void post(Job job, std::shared_ptr<const CancelToken> progress = nullptr);
  // Runs `job` on the thread and waits for it (start-up: the GL context is made on its thread).
  void run_and_wait(Job job);
  // Work the thread does each time it runs out of jobs, before it sleeps (the GL thread reads back
  // the frames it left in readback while it had more to draw). It counts as a job: queued() and
  // stalled_for() see it, so a GPU fence that never signals stops the watchdog's feed too.
  void set_idle_work(Job work);

  size_t queued() const;  // posted and not yet finished, the running one included
  bool busy() const { return queued() > 0; }
  // How long the running job has gone without progress (a start, or a poll of its token); zero when
  // idle. Called from the event loop; it compares what it sees with what it saw last time.
  Clock::duration stalled_for(Clock::time_point now);
  const std::string& name() const { return name_; }

 private:
  struct Entry {
    Job job;
    std::shared_ptr<const CancelToken> progress;
  };
  void run();

  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Entry> jobs_;
  bool running_job_ = false;
  bool stop_ = false;
  Job idle_work_;
  bool idle_work_due_ = false;  // a job ran since the idle work last did
  uint64_t started_jobs_ = 0;   // serial of the running job
  std::shared_ptr<const CancelToken> current_progress_;
  // The loop's view (stalled_for): what it saw last and since when nothing changed.
  uint64_t seen_serial_ = 0;
  uint64_t seen_polls_ = 0;
  Clock::time_point seen_since_ = Clock::now();
  std::thread thread_;  // last: started after, and joined before, the state above
};

// Results posted from any thread, run on the event loop's thread: post() queues a callback and wakes
// the loop through an eventfd; the loop's handler for fd() calls drain().
class LoopMailbox {
 public:
  static Result<std::unique_ptr<LoopMailbox>> create();
  void post(std::function<void()> callback);
  int fd() const { return event_.get(); }
  // Runs every callback posted so far, in order (on the loop's thread).
  void drain();

 private:
  explicit LoopMailbox(UniqueFd event) : event_(std::move(event)) {}
  UniqueFd event_;
  std::mutex mutex_;
  std::vector<std::function<void()>> posted_;
};

}  // namespace envmap::server
