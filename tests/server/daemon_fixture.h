// A fixture with one envmapd per test, started with the arguments the suite names (the test is
// skipped, saying why, when the daemon cannot start: no GL here) and stopped with SIGTERM, which must
// end it with status 0. client() is a connection that has said hello.
#pragma once

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "daemon_process.h"

namespace envmap::server::testing {

class DaemonTest : public ::testing::Test {
 protected:
  DaemonTest(std::vector<std::string> args, std::string client_name)
      : args_(std::move(args)), client_name_(std::move(client_name)) {}

  void SetUp() override {
    std::string why;
    if (!daemon_.start(args_, why)) GTEST_SKIP() << why;
  }
  void TearDown() override {
    if (daemon_.pid() > 0) {
      EXPECT_EQ(daemon_.stop(SIGTERM), std::optional<int>(0)) << daemon_.log_text();
    }
  }
  // Offers versions 1..max_version; the daemon takes the newest it speaks, which is max_version here.
  TestClient client(uint32_t max_version = 2) {
    std::optional<TestClient> c = TestClient::connect(daemon_.socket());
    // A helper returning a value cannot ASSERT: leave the test by an exception (GoogleTest reports
    // it as a failure) rather than dereference an empty optional.
    if (!c) throw std::runtime_error("cannot connect to " + daemon_.socket());
    EXPECT_TRUE(c->send(protocol::Hello{.min_version = 1, .max_version = max_version, .client_name = client_name_}, 1));
    std::optional<protocol::HelloReply> h = c->expect<protocol::HelloReply>(1);
    EXPECT_TRUE(h && h->version == max_version);
    return std::move(*c);
  }

  DaemonProcess daemon_;

 private:
  std::vector<std::string> args_;
  std::string client_name_;
};

}  // namespace envmap::server::testing
