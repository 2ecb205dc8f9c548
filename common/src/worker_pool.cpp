#include "common/worker_pool.h"

#include <pthread.h>
#include <signal.h>

#include <algorithm>

namespace envmap {

WorkerPool::WorkerPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  workers_.reserve(threads - 1);
  // The workers start with every signal blocked (a new thread inherits its creator's mask): a
  // process that takes its signals through signalfd, as envmapd does, blocks them only in the
  // threads it knows of, and a SIGTERM delivered to a worker would kill it instead.
  sigset_t all, previous;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &previous);
  for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { worker_loop(); });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::run(size_t tasks, const std::function<void(size_t)>& fn) {
  if (tasks == 0) return;
  if (workers_.empty() || tasks == 1) {
    for (size_t k = 0; k < tasks; ++k) fn(k);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    fn_ = &fn;
    tasks_ = tasks;
    next_ = 0;
    unfinished_ = tasks;
    ++generation_;
  }
  wake_.notify_all();
  drain();
  std::unique_lock lock(mutex_);
  done_.wait(lock, [this] { return unfinished_ == 0; });
  fn_ = nullptr;
}

void WorkerPool::drain() {
  // One lock per task: tasks are chunks of thousands of elements, so the lock is not the cost.
  std::unique_lock lock(mutex_);
  while (fn_ != nullptr && next_ < tasks_) {
    const size_t k = next_++;
    const std::function<void(size_t)>& fn = *fn_;
    lock.unlock();
    fn(k);
    lock.lock();
    if (--unfinished_ == 0) done_.notify_one();
  }
}

void WorkerPool::worker_loop() {
  unsigned long long seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    drain();
  }
}

}  // namespace envmap
