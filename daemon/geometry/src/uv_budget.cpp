#include "uv_budget.h"

namespace envmap::uv_detail {

bool TaskCount::publish(size_t n) {
  const size_t mine = pending_ + n;
  const size_t total = shared_->published.fetch_add(mine, std::memory_order_relaxed) + mine;
  pending_ = 0;
  if (total > shared_->limit) {
    reached_ = total;
    headroom_ = 0;
    return false;
  }
  // Near the limit every task may only count its share of what is left before it looks again, so
  // the tasks together overshoot by little; far from it, one publish per kPublishEvery elements.
  headroom_ = std::min(kPublishEvery, (shared_->limit - total) / shared_->threads);
  return true;
}

}  // namespace envmap::uv_detail
