#include "server/output_queue.h"

#include <cassert>

namespace envmap::server {

bool OutputQueue::push(std::vector<uint8_t> bytes, UniqueFd fd, Reservation memory) {
  if (!fits(bytes.size())) return false;
  push_unbounded(std::move(bytes), std::move(fd), std::move(memory));
  return true;
}

void OutputQueue::push_unbounded(std::vector<uint8_t> bytes, UniqueFd fd, Reservation memory) {
  assert(!bytes.empty() && "a frame has at least a header");
  queued_ += bytes.size();
  messages_.push_back(Message{std::move(bytes), std::move(fd), std::move(memory), 0});
}

OutputQueue::Flush OutputQueue::flush(int socket_fd, int* error) {
  while (!messages_.empty()) {
    Message& m = messages_.front();
    // The fd goes with the first write of its message only; after that it has been passed.
    const int fd = m.offset == 0 && m.fd.valid() ? m.fd.get() : -1;
    const WriteResult w = write_with_fd(socket_fd, std::span<const uint8_t>(m.bytes).subspan(m.offset), fd);
    switch (w.status) {
      case IoStatus::WouldBlock: return Flush::Pending;
      case IoStatus::Closed: return Flush::Closed;
      case IoStatus::Error:
        if (error) *error = w.error;
        return Flush::Error;
      case IoStatus::Ok: break;
    }
    if (fd >= 0) m.fd.reset();  // the receiver has its own copy now
    m.offset += w.bytes;
    queued_ -= w.bytes;
    sent_total_ += w.bytes;
    if (m.offset < m.bytes.size()) continue;  // short write: try again, the socket may take more
    // Spare buffers are for the small, frequent replies; a large one goes back to the allocator.
    if (spare_.size() < kSpareBuffers && m.bytes.capacity() <= kSpareBufferMax) {
      m.bytes.clear();
      spare_.push_back(std::move(m.bytes));
    }
    messages_.pop_front();
  }
  return Flush::Drained;
}

std::vector<uint8_t> OutputQueue::take_buffer() {
  if (spare_.empty()) return {};
  std::vector<uint8_t> b = std::move(spare_.back());
  spare_.pop_back();
  return b;
}

}  // namespace envmap::server
