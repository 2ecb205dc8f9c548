#include "server/memory_budget.h"

#include <cstdio>
#include <utility>

#include "common/enum_names.h"

namespace envmap::server {

std::string_view memory_use_name(MemoryUse use) {
  static constexpr EnumName<MemoryUse> names[] = {{MemoryUse::Meshes, "meshes"}, {MemoryUse::Scene, "scene"},
                                                  {MemoryUse::Input, "input"},   {MemoryUse::Output, "output"},
                                                  {MemoryUse::Memfd, "memfd"},   {MemoryUse::Work, "work"}};
  return name_of(names, use, "?");
}

std::string format_bytes(uint64_t bytes) {
  char text[32];
  if (bytes < (uint64_t{1} << 10))
    std::snprintf(text, sizeof text, "%llu B", static_cast<unsigned long long>(bytes));
  else if (bytes < (uint64_t{1} << 20))
    std::snprintf(text, sizeof text, "%.1f KiB", static_cast<double>(bytes) / 1024.0);
  else if (bytes < (uint64_t{1} << 30))
    std::snprintf(text, sizeof text, "%.1f MiB", static_cast<double>(bytes) / 1048576.0);
  else
    std::snprintf(text, sizeof text, "%.2f GiB", static_cast<double>(bytes) / 1073741824.0);
  return text;
}

Reservation& Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    release();
    budget_ = std::exchange(other.budget_, nullptr);
    use_ = other.use_;
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

bool Reservation::resize(uint64_t bytes) {
  if (!budget_) return bytes == 0;
  if (!budget_->change(use_, bytes_, bytes, false)) return false;
  bytes_ = bytes;
  return true;
}

void Reservation::resize_anyway(uint64_t bytes) {
  if (!budget_) return;
  budget_->change(use_, bytes_, bytes, true);
  bytes_ = bytes;
}

void Reservation::release() {
  if (!budget_) return;
  budget_->change(use_, bytes_, 0, true);
  budget_ = nullptr;
  bytes_ = 0;
}

bool MemoryBudget::change(MemoryUse use, uint64_t from, uint64_t to, bool anyway) {
  std::lock_guard lock(mutex_);
  uint64_t& mine = by_use_[static_cast<size_t>(use)];
  if (to > from) {
    const uint64_t more = to - from;
    // Written to stay clear of overflow: `more` may be a hostile estimate near 2^64.
    if (!anyway && (more > total_ || used_ > total_ - more)) {
      ++refusals_;
      return false;
    }
    used_ += more;
    mine += more;
    if (used_ > peak_) peak_ = used_;
  } else {
    used_ -= from - to;
    mine -= from - to;
  }
  return true;
}

Reservation MemoryBudget::try_reserve(MemoryUse use, uint64_t bytes) {
  if (!change(use, 0, bytes, false)) return {};
  return Reservation(this, use, bytes);
}

Reservation MemoryBudget::reserve_anyway(MemoryUse use, uint64_t bytes) {
  change(use, 0, bytes, true);
  return Reservation(this, use, bytes);
}

MemoryBudget::Snapshot MemoryBudget::snapshot() const {
  std::lock_guard lock(mutex_);
  return Snapshot{.total = total_, .used = used_, .peak = peak_, .by_use = by_use_, .refusals = refusals_};
}

uint64_t MemoryBudget::available() const {
  std::lock_guard lock(mutex_);
  return used_ >= total_ ? 0 : total_ - used_;
}

std::string MemoryBudget::refusal(std::string_view what, uint64_t wanted) const {
  return "over the memory budget: " + format_bytes(wanted) + " wanted for " + std::string(what) + ", " +
         format_bytes(available()) + " of " + format_bytes(total_) + " free (--memory-budget)";
}

}  // namespace envmap::server
