#include "server/output_queue.h"

#include <gtest/gtest.h>
#include <sys/socket.h>

#include <numeric>

#include "server/memfd.h"
#include "server_test_support.h"

namespace envmap::server {
namespace {

std::vector<uint8_t> bytes(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed + i * 7);
  return v;
}

std::vector<uint8_t> read_all_available(int fd, std::vector<UniqueFd>& fds) {
  std::vector<uint8_t> out;
  std::vector<uint8_t> chunk(1 << 16);
  for (;;) {
    ReadResult r = read_with_fds(fd, chunk, fds);
    if (r.status != IoStatus::Ok) break;
    out.insert(out.end(), chunk.begin(), chunk.begin() + static_cast<ptrdiff_t>(r.bytes));
  }
  return out;
}

TEST(OutputQueue, RefusesAMessagePastTheLimitAndKeepsTheRest) {
  OutputQueue q(100);
  EXPECT_TRUE(q.push(bytes(60, 1)));
  EXPECT_FALSE(q.fits(41));
  EXPECT_FALSE(q.push(bytes(41, 2)));
  EXPECT_EQ(q.bytes_queued(), 60u);
  EXPECT_TRUE(q.push(bytes(40, 3)));
  EXPECT_EQ(q.messages_queued(), 2u);
  EXPECT_FALSE(q.fits(SIZE_MAX));  // no overflow in the check
}

TEST(OutputQueue, WritesInOrderAcrossShortWritesAndResumesAfterWouldBlock) {
  UniqueFd a, b;
  testing::socket_pair(a, b);
  int small = 4096;
  ASSERT_EQ(::setsockopt(a.get(), SOL_SOCKET, SO_SNDBUF, &small, sizeof small), 0);
  OutputQueue q(size_t{8} << 20);
  const std::vector<uint8_t> m1 = bytes(300000, 1), m2 = bytes(5000, 9);
  ASSERT_TRUE(q.push(m1));
  ASSERT_TRUE(q.push(m2));
  std::vector<uint8_t> received;
  std::vector<UniqueFd> fds;
  int rounds = 0;
  for (;;) {
    OutputQueue::Flush f = q.flush(a.get());
    ASSERT_NE(f, OutputQueue::Flush::Error);
    std::vector<uint8_t> got = read_all_available(b.get(), fds);
    received.insert(received.end(), got.begin(), got.end());
    if (f == OutputQueue::Flush::Drained) break;
    ASSERT_LT(++rounds, 100000);
  }
  std::vector<uint8_t> rest = read_all_available(b.get(), fds);
  received.insert(received.end(), rest.begin(), rest.end());
  std::vector<uint8_t> expected = m1;
  expected.insert(expected.end(), m2.begin(), m2.end());
  EXPECT_GT(rounds, 0) << "the small send buffer should have forced several rounds";
  EXPECT_EQ(received, expected);
  EXPECT_EQ(q.bytes_queued(), 0u);
  EXPECT_EQ(q.bytes_sent(), expected.size());
  EXPECT_GE(q.take_buffer().capacity(), 5000u);  // sent buffers come back for reuse
}

TEST(OutputQueue, PassesADescriptorWithItsMessage) {
  UniqueFd a, b;
  testing::socket_pair(a, b);
  const std::vector<uint8_t> payload = bytes(1000, 5);
  Result<UniqueFd> memfd = make_sealed_memfd("test", payload);
  ASSERT_TRUE(memfd) << memfd.error().message;
  OutputQueue q(1 << 20);
  ASSERT_TRUE(q.push(bytes(10, 0)));
  ASSERT_TRUE(q.push(bytes(24, 1), std::move(memfd.value())));
  ASSERT_EQ(q.flush(a.get()), OutputQueue::Flush::Drained);
  std::vector<UniqueFd> fds;
  std::vector<uint8_t> got = read_all_available(b.get(), fds);
  EXPECT_EQ(got.size(), 34u);
  ASSERT_EQ(fds.size(), 1u);
  EXPECT_EQ(memfd_seals(fds[0].get()), static_cast<int>(kFrameSeals));
  std::vector<uint8_t> back(payload.size());
  ASSERT_EQ(::pread(fds[0].get(), back.data(), back.size(), 0), static_cast<ssize_t>(back.size()));
  EXPECT_EQ(back, payload);
}

TEST(OutputQueue, ReportsAPeerThatHungUp) {
  UniqueFd a, b;
  testing::socket_pair(a, b);
  b.reset();
  OutputQueue q(1 << 20);
  ASSERT_TRUE(q.push(bytes(10, 0)));
  const OutputQueue::Flush f = q.flush(a.get());  // no SIGPIPE: MSG_NOSIGNAL
  EXPECT_TRUE(f == OutputQueue::Flush::Closed || f == OutputQueue::Flush::Error);
}

}  // namespace
}  // namespace envmap::server
