#include "server/job_thread.h"

#include <pthread.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <future>

namespace envmap::server {

JobThread::JobThread(std::string name) : name_(std::move(name)) {
  thread_ = std::thread([this] {
    // Signals go to the event loop's signalfd (signals.h): a worker must never take one.
    sigset_t all;
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, nullptr);
    pthread_setname_np(pthread_self(), name_.substr(0, 15).c_str());
    run();
  });
}

JobThread::~JobThread() {
  std::deque<Entry> dropped;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    dropped.swap(jobs_);  // destroyed here, outside the lock: they may release reservations
  }
  wake_.notify_all();
  dropped.clear();
  thread_.join();
}

void JobThread::post(Job job, std::shared_ptr<const CancelToken> progress) {
  {
    std::lock_guard lock(mutex_);
    if (stop_) return;
    jobs_.push_back(Entry{std::move(job), std::move(progress)});
  }
  wake_.notify_one();
}

void JobThread::run_and_wait(Job job) {
  std::promise<void> done;
  std::future<void> finished = done.get_future();
  post([&job, &done] {
    job();
    done.set_value();
  });
  finished.wait();
}

size_t JobThread::queued() const {
  std::lock_guard lock(mutex_);
  return jobs_.size() + (running_job_ ? 1 : 0);
}

JobThread::Clock::duration JobThread::stalled_for(Clock::time_point now) {
  std::lock_guard lock(mutex_);
  if (!running_job_) {
    seen_since_ = now;
    return Clock::duration::zero();
  }
  const uint64_t polls = current_progress_ ? current_progress_->polls() : 0;
  if (started_jobs_ != seen_serial_ || polls != seen_polls_) {
    seen_serial_ = started_jobs_;
    seen_polls_ = polls;
    seen_since_ = now;
  }
  return now - seen_since_;
}

void JobThread::set_idle_work(Job work) {
  std::lock_guard lock(mutex_);
  idle_work_ = std::move(work);
}

void JobThread::run() {
  for (;;) {
    Entry entry;
    {
      std::unique_lock lock(mutex_);
      if (!stop_ && jobs_.empty() && idle_work_due_ && idle_work_) {
        entry.job = idle_work_;  // a copy: set_idle_work may replace it meanwhile
        idle_work_due_ = false;
      } else {
        wake_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
        if (stop_) return;
        entry = std::move(jobs_.front());
        jobs_.pop_front();
        idle_work_due_ = true;
      }
      running_job_ = true;
      ++started_jobs_;
      current_progress_ = entry.progress;
    }
    entry.job();
    entry = Entry{};  // the job's captures (reservations, buffers) go before the thread is idle
    std::lock_guard lock(mutex_);
    running_job_ = false;
    current_progress_.reset();
  }
}

Result<std::unique_ptr<LoopMailbox>> LoopMailbox::create() {
  const int fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (fd < 0) return Error{std::string("eventfd: ") + std::strerror(errno)};
  return std::unique_ptr<LoopMailbox>(new LoopMailbox(UniqueFd(fd)));
}

void LoopMailbox::post(std::function<void()> callback) {
  {
    std::lock_guard lock(mutex_);
    posted_.push_back(std::move(callback));
  }
  const uint64_t one = 1;
  // EAGAIN only when the counter is near 2^64: the loop is woken already.
  [[maybe_unused]] const ssize_t n = ::write(event_.get(), &one, sizeof one);
}

void LoopMailbox::drain() {
  uint64_t count = 0;
  [[maybe_unused]] const ssize_t n = ::read(event_.get(), &count, sizeof count);
  std::vector<std::function<void()>> batch;
  {
    std::lock_guard lock(mutex_);
    batch.swap(posted_);
  }
  for (auto& callback : batch) callback();
}

}  // namespace envmap::server
