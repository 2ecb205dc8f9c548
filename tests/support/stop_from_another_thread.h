// A stop requested from another thread while a test's work runs on this one, the way a disconnect or
// a newer pose cancels a job: either after a short delay, or only once the work is seen polling the
// token (so it has demonstrably started). The cancellation suites of the ray tracer and of the UV
// generator race their long jobs against it in both ways.
#pragma once

#include <chrono>
#include <cstdint>
#include <thread>

#include "common/cancel.h"

namespace envmap::test {

class StopFromAnotherThread {
 public:
  // wait_for_polls: request the stop once `token` has been polled `polls` times; else
  // after 20 ms, whether or not the work has started.
  StopFromAnotherThread(CancelToken& token, bool wait_for_polls, uint64_t polls)
      : thread_([&token, wait_for_polls, polls] {
          if (wait_for_polls) {
            while (token.polls() < polls) std::this_thread::yield();
          } else {
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          }
          token.request_stop();
        }) {}
  ~StopFromAnotherThread() { join(); }
  StopFromAnotherThread(const StopFromAnotherThread&) = delete;
  StopFromAnotherThread& operator=(const StopFromAnotherThread&) = delete;

  // Waits until the stop has been requested.
  void join() {
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::thread thread_;
};

}  // namespace envmap::test
