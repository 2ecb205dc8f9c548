// A connection's outgoing messages: whole frames queued in order, written without blocking as the
// socket accepts them, each with an optional descriptor that travels with its first byte.
//
// Bounded: push() refuses a message that would take the queued bytes past the limit, and the caller
// applies the documented policy (transport.h: the reply becomes a limit_exceeded error). Sent
// buffers are kept (a few) and handed out again by take_buffer(), so steady-state replies reuse
// their memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "common/socket_io.h"
#include "common/unique_fd.h"
#include "server/memory_budget.h"

namespace envmap::server {

class OutputQueue {
 public:
  explicit OutputQueue(size_t max_bytes) : max_bytes_(max_bytes) {}

  // Queues `bytes` (non-empty) with `fd` (may be invalid) and the budget reservation that pays for
  // them (released once they are sent). False, leaving the queue as it was and dropping the message,
  // when it would exceed max_bytes.
  bool push(std::vector<uint8_t> bytes, UniqueFd fd = {}, Reservation memory = {});
  // The same without the bound: for the small error frames that tell a client why its reply is not
  // coming (a connection is never dropped without one; reading pauses while output is queued, so
  // they cannot pile up).
  void push_unbounded(std::vector<uint8_t> bytes, UniqueFd fd = {}, Reservation memory = {});
  // Whether a message of `size` bytes would be accepted now.
  bool fits(size_t size) const { return size <= max_bytes_ && queued_ <= max_bytes_ - size; }

  enum class Flush { Drained, Pending, Closed, Error };
  // Writes until the queue is empty (Drained), the socket would block (Pending), or it fails.
  Flush flush(int socket_fd, int* error = nullptr);

  bool empty() const { return messages_.empty(); }
  size_t bytes_queued() const { return queued_; }
  size_t messages_queued() const { return messages_.size(); }
  size_t max_bytes() const { return max_bytes_; }
  uint64_t bytes_sent() const { return sent_total_; }
  // Bytes ever queued: after push(), the stream offset at which that message ends (memfd frames are
  // tracked by it until the peer has read that far, SPEC.md §6).
  uint64_t bytes_pushed() const { return sent_total_ + queued_; }

  // An empty vector, with the capacity of a sent message's buffer when one is available.
  std::vector<uint8_t> take_buffer();

 private:
  struct Message {
    std::vector<uint8_t> bytes;
    UniqueFd fd;
    Reservation memory;
    size_t offset = 0;  // bytes already written
  };
  static constexpr size_t kSpareBuffers = 2;
  static constexpr size_t kSpareBufferMax = size_t{1} << 20;
  size_t max_bytes_;
  size_t queued_ = 0;  // unsent bytes
  uint64_t sent_total_ = 0;
  std::deque<Message> messages_;
  std::vector<std::vector<uint8_t>> spare_;
};

}  // namespace envmap::server
