// What handing a memfd frame over costs the daemon once its pixels are written: WritableMemfd::seal,
// which must unmap the daemon's writable mapping before the kernel accepts F_SEAL_WRITE (memfd.h).
// The unmapping is the part that shared-memory huge pages change: run it once with
// /sys/kernel/mm/transparent_hugepage/shmem_enabled at "never" and once at "advise" (the package's
// envmapd-hugepages.conf); the label says which this run had. padded:1 is the daemon's frame, padded
// to whole huge pages where that is on offer (frame_memfd_size); padded:0 is the file of the image's
// own length, as before 0.4.0: the part of a huge page past its end falls back to small pages.
//
//   ./build/bench/memfd_seal_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstring>
#include <fstream>
#include <string>

#include "server/memfd.h"

namespace envmap::server {
namespace {

std::string shmem_setting() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/shmem_enabled");
  std::string line;
  std::getline(in, line);
  const size_t open = line.find('['), close = line.find(']');
  return open != std::string::npos && close > open ? "shmem_enabled=" + line.substr(open + 1, close - open - 1)
                                                   : "no THP";
}

// A frame of width x height RGBA8, prepared (created, paged in, filled) outside the timing, as the
// MemfdPool and the readback do; then sealed.
void BM_SealFrame(benchmark::State& state) {
  const size_t bytes = static_cast<size_t>(state.range(0)) * static_cast<size_t>(state.range(1)) * 4;
  const size_t file_size = state.range(2) != 0 ? frame_memfd_size(bytes) : bytes;
  for (auto _ : state) {
    state.PauseTiming();
    Result<WritableMemfd> frame = WritableMemfd::create("envmapd-bench", bytes, file_size);
    if (!frame) {
      state.SkipWithError(frame.error().message.c_str());
      return;
    }
    std::memset(frame->bytes().data(), 0x5a, bytes);
    state.ResumeTiming();
    Result<UniqueFd> sealed = frame->seal();
    state.PauseTiming();
    if (!sealed) {
      state.SkipWithError(sealed.error().message.c_str());
      return;
    }
    sealed->reset();
    state.ResumeTiming();
  }
  state.SetLabel(shmem_setting() + ", file " + std::to_string(file_size) + " bytes");
  state.counters["pages_4k"] = static_cast<double>(file_size / 4096);
}

BENCHMARK(BM_SealFrame)
    ->ArgNames({"w", "h", "padded"})
    ->Args({512, 512, 1})
    ->Args({1920, 1080, 0})
    ->Args({1920, 1080, 1})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace
}  // namespace envmap::server

BENCHMARK_MAIN();
