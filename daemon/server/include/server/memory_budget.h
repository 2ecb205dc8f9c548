// The daemon's one memory budget (--memory-budget, [limits] memory_budget): every byte a client can
// make the daemon hold is reserved here before it is spent, so a request that would not fit is
// refused (over_budget) instead of growing the process until the kernel or systemd kills it.
//
// What is counted, by use (the resources reply reports each):
//   meshes  uploaded meshes in the mesh table;
//   scene   the current scene: the mirror mesh, the environment faces, their GL textures (host memory
//           on llvmpipe), the renderer's UV buffer and the UV cache;
//   input   request bodies being received (reserved from the header, before the body arrives) and
//           being decoded;
//   output  encoded replies waiting in output queues;
//   memfd   memfd frames created and not yet released by their client (SPEC.md §6);
//   work    what a job allocates while it runs: frame images, PNG encoding, UV buffers, ray traces.
// The counts are estimates made from sizes known before the work (header lengths, image sizes,
// triangle counts), documented where each is made; they are not a malloc hook. Everything that has no
// client-controlled size (the GL context, code, small per-connection state) is the fixed baseline
// that MemoryBudget does not count: MemoryMax= in the unit is the budget plus that baseline.
//
// Thread-safe: the event loop reserves for admission and the workers grow and release their own
// reservations. A Reservation is the RAII handle of one amount; it moves with the work it pays for
// (a job, a reply in an output queue) and gives the bytes back when destroyed.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>

namespace envmap::server {

enum class MemoryUse : uint8_t { Meshes, Scene, Input, Output, Memfd, Work };
inline constexpr size_t kMemoryUseCount = 6;
std::string_view memory_use_name(MemoryUse use);  // "meshes", "scene", ...

class MemoryBudget;

class Reservation {
 public:
  Reservation() = default;
  Reservation(Reservation&& other) noexcept { *this = std::move(other); }
  Reservation& operator=(Reservation&& other) noexcept;
  Reservation(const Reservation&) = delete;
  Reservation& operator=(const Reservation&) = delete;
  ~Reservation() { release(); }

  uint64_t bytes() const { return bytes_; }
  bool empty() const { return budget_ == nullptr; }
  // Changes the amount to `bytes`: growing fails (and changes nothing) when the budget cannot take
  // the difference; shrinking always succeeds.
  bool resize(uint64_t bytes);
  // The same, but always succeeds: for memory that already exists (the state after a change the
  // daemon made anyway), so the budget reports the truth; later requests then find less room.
  void resize_anyway(uint64_t bytes);
  void release();

 private:
  friend class MemoryBudget;
  Reservation(MemoryBudget* budget, MemoryUse use, uint64_t bytes) : budget_(budget), use_(use), bytes_(bytes) {}
  MemoryBudget* budget_ = nullptr;
  MemoryUse use_ = MemoryUse::Work;
  uint64_t bytes_ = 0;
};

class MemoryBudget {
 public:
  explicit MemoryBudget(uint64_t total_bytes) : total_(total_bytes) {}
  MemoryBudget(const MemoryBudget&) = delete;
  MemoryBudget& operator=(const MemoryBudget&) = delete;

  // `bytes` of `use`, or an empty Reservation (and a counted refusal) when they do not fit.
  Reservation try_reserve(MemoryUse use, uint64_t bytes);
  // Always succeeds (see Reservation::resize_anyway).
  Reservation reserve_anyway(MemoryUse use, uint64_t bytes);

  struct Snapshot {
    uint64_t total = 0;
    uint64_t used = 0;
    uint64_t peak = 0;
    std::array<uint64_t, kMemoryUseCount> by_use{};
    uint64_t refusals = 0;  // try_reserve and resize calls that did not fit
    uint64_t of(MemoryUse use) const { return by_use[static_cast<size_t>(use)]; }
  };
  Snapshot snapshot() const;
  uint64_t total() const { return total_; }
  uint64_t available() const;
  // "over the memory budget: 300 MiB wanted for <what>, 120 MiB of 512 MiB free": the error detail.
  std::string refusal(std::string_view what, uint64_t wanted) const;

 private:
  friend class Reservation;
  bool change(MemoryUse use, uint64_t from, uint64_t to, bool anyway);
  const uint64_t total_;
  mutable std::mutex mutex_;
  uint64_t used_ = 0;
  uint64_t peak_ = 0;
  uint64_t refusals_ = 0;
  std::array<uint64_t, kMemoryUseCount> by_use_{};
};

// "12.5 MiB": sizes in log lines and error details.
std::string format_bytes(uint64_t bytes);

}  // namespace envmap::server
