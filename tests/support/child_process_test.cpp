// The spawner the suites, the benchmarks and the thin-client example start envmapd with: exit
// statuses, the log file, the extra environment, readiness with a deadline, and stopping.
#include "test_support/child_process.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>

#include "temp_dir.h"
#include "text_file.h"

namespace envmap {
namespace {

using std::chrono::milliseconds;

TEST(ChildProcess, ReportsTheExitStatus) {
  Result<ChildProcess> ok = ChildProcess::spawn({.argv = {"sh", "-c", "exit 0"}});
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(ok->wait(milliseconds(10000)), 0);
  EXPECT_FALSE(ok->running());
  Result<ChildProcess> three = ChildProcess::spawn({.argv = {"sh", "-c", "exit 3"}});
  ASSERT_TRUE(three);
  EXPECT_EQ(three->wait(milliseconds(10000)), 3);
}

TEST(ChildProcess, AProgramThatDoesNotExistIsAnError) {
  Result<ChildProcess> missing = ChildProcess::spawn({.argv = {"/nonexistent/envmapd-test-program"}});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/envmapd-test-program"), std::string::npos);
  EXPECT_FALSE(ChildProcess::spawn({}));
}

TEST(ChildProcess, StderrAndOptionallyStdoutGoToTheLogWithTheExtraEnvironment) {
  test::TempDir dir;
  const std::string log = dir.file("child.log");
  Result<ChildProcess> child = ChildProcess::spawn({.argv = {"sh", "-c", "echo out-$ENVMAP_CHILD_TEST; echo err >&2"},
                                                    .log_path = log,
                                                    .stdout_to_log = true,
                                                    .env = {{"ENVMAP_CHILD_TEST", "42"}}});
  ASSERT_TRUE(child);
  EXPECT_EQ(child->wait(milliseconds(10000)), 0);
  const std::string text = test::read_text_file(log);
  EXPECT_NE(text.find("out-42"), std::string::npos) << text;
  EXPECT_NE(text.find("err"), std::string::npos) << text;
}

TEST(ChildProcess, WaitReadyTellsReadyFromExitedFromTimedOut) {
  Result<ChildProcess> sleeper = ChildProcess::spawn({.argv = {"sleep", "30"}});
  ASSERT_TRUE(sleeper);
  int polls = 0;
  EXPECT_TRUE(sleeper->wait_ready([&] { return ++polls >= 3; }, milliseconds(10000)).ok());
  EXPECT_EQ(polls, 3);
  const Status late = sleeper->wait_ready([] { return false; }, milliseconds(100));
  ASSERT_FALSE(late.ok());
  EXPECT_NE(late.error().message.find("not ready within 100 ms"), std::string::npos) << late.error().message;

  Result<ChildProcess> quitter = ChildProcess::spawn({.argv = {"sh", "-c", "exit 7"}});
  ASSERT_TRUE(quitter);
  const Status gone = quitter->wait_ready([] { return false; }, milliseconds(10000));
  ASSERT_FALSE(gone.ok());
  EXPECT_NE(gone.error().message.find("status 7"), std::string::npos) << gone.error().message;
}

TEST(ChildProcess, StopSignalsAndReaps) {
  Result<ChildProcess> child = ChildProcess::spawn({.argv = {"sleep", "30"}});
  ASSERT_TRUE(child);
  const pid_t pid = child->pid();
  EXPECT_EQ(child->stop(SIGTERM, milliseconds(10000)), 128 + SIGTERM);
  EXPECT_FALSE(child->running());
  EXPECT_NE(::kill(pid, 0), 0) << "the child was not reaped";
  EXPECT_EQ(child->stop(SIGTERM, milliseconds(100)), std::nullopt);  // nothing left to stop
}

TEST(ChildProcess, AChildThatIgnoresTheSignalIsKilledAfterTheTimeout) {
  // exec: sleep itself ignores SIGTERM (an ignored signal stays ignored across exec), and no grandchild
  // outlives the test holding its output pipe.
  Result<ChildProcess> stubborn = ChildProcess::spawn({.argv = {"sh", "-c", "trap '' TERM; exec sleep 30"}});
  ASSERT_TRUE(stubborn);
  // Let the shell install its trap before the signal comes.
  ASSERT_TRUE(stubborn->wait_ready([] { return true; }, milliseconds(1000)).ok());
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_EQ(stubborn->stop(SIGTERM, milliseconds(300)), std::nullopt);
  EXPECT_FALSE(stubborn->running());
}

}  // namespace
}  // namespace envmap
