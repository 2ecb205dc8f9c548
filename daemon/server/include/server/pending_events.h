// The events a subscriber has not been sent yet (SPEC.md §5.19), coalesced so that a client that
// reads slowly, or not at all, costs the daemon a fixed few bytes instead of a growing queue: one
// slot per event kind, a newer event replacing the older (the faces of environment changes are
// united, so what the client finally gets still names every face that changed since its last event).
// The transport writes the slots out only while the connection's output queue is empty.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "protocol/messages.h"

namespace envmap::server {

class PendingEvents {
 public:
  // Keeps `event` in its kind's slot, merged with what is pending there.
  void merge(const protocol::Event& event);
  bool empty() const;
  // The pending events in kind order, emptying the slots.
  std::vector<protocol::Event> take();

 private:
  std::array<std::optional<protocol::Event>, protocol::kEventKindCount> slots_{};
};

}  // namespace envmap::server
