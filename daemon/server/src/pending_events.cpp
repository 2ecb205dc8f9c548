#include "server/pending_events.h"

namespace envmap::server {

void PendingEvents::merge(const protocol::Event& event) {
  std::optional<protocol::Event>& slot = slots_[static_cast<size_t>(event.kind)];
  const uint32_t faces = slot ? slot->faces | event.faces : event.faces;
  slot = event;
  slot->faces = faces;  // 0 for the kinds without faces: both were 0
}

bool PendingEvents::empty() const {
  for (const auto& slot : slots_)
    if (slot) return false;
  return true;
}

std::vector<protocol::Event> PendingEvents::take() {
  std::vector<protocol::Event> out;
  for (auto& slot : slots_) {
    if (slot) out.push_back(*slot);
    slot.reset();
  }
  return out;
}

}  // namespace envmap::server
