// A small fixed pool of worker threads for data-parallel loops (the UV generator's passes over large
// meshes). run(tasks, fn) calls fn(0) ... fn(tasks - 1), each exactly once, spread over the workers
// and the calling thread, and returns when all have finished. Tasks are handed out in index order
// from one shared counter, so callers that write task k's results to slot k get output that does not
// depend on the thread count or on scheduling.
//
// The workers are started once and sleep between runs: a frame's passes cost a wake-up each, not a
// thread creation. A pool of one thread runs everything on the caller and starts no thread at all.
// Workers block every signal, so they never take a signal meant for the process's own threads.
// run() is not reentrant and is meant for one caller at a time (the pool belongs to one generator);
// fn must not throw.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace envmap {

class WorkerPool {
 public:
  // `threads` counts the caller: 1 starts no worker. 0 means one per hardware thread.
  explicit WorkerPool(unsigned threads = 1);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  unsigned threads() const { return static_cast<unsigned>(workers_.size()) + 1; }

  void run(size_t tasks, const std::function<void(size_t task)>& fn);

 private:
  void worker_loop();
  void drain();  // takes tasks of the current run until none is left

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;  // workers: a new run, or stop
  std::condition_variable done_;  // caller: the last task of the run finished
  const std::function<void(size_t)>* fn_ = nullptr;
  size_t tasks_ = 0;
  size_t next_ = 0;        // the next task to hand out (under mutex_)
  size_t unfinished_ = 0;  // tasks handed out or waiting, not yet finished (under mutex_)
  unsigned long long generation_ = 0;
  bool stop_ = false;
};

}  // namespace envmap
