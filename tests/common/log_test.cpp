// The one log: the line format outside and inside the journal, the level filter, and that a message
// cannot forge a second record.
#include "common/log.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "common/unique_fd.h"

namespace envmap {
namespace {

// What log() writes to stderr while `body` runs.
template <class Body>
std::string captured_stderr(Body body) {
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) return "<no pipe>";
  UniqueFd read_end(pipe_fds[0]), write_end(pipe_fds[1]);
  UniqueFd saved(::dup(STDERR_FILENO));
  ::dup2(write_end.get(), STDERR_FILENO);
  body();
  ::dup2(saved.get(), STDERR_FILENO);
  write_end.reset();
  std::string text;
  char chunk[1024];
  for (ssize_t n; (n = ::read(read_end.get(), chunk, sizeof chunk)) > 0;) text.append(chunk, static_cast<size_t>(n));
  return text;
}

class Log : public ::testing::Test {
 protected:
  void TearDown() override {
    set_log_level(LogLevel::Info);
    set_log_journal_prefix(false);
    set_log_program("envmap");
  }
};

TEST_F(Log, LinesNameTheProgramAndTheLevel) {
  set_log_journal_prefix(false);
  set_log_program("envmap-test");
  EXPECT_EQ(captured_stderr([] { log_warning("disk on fire"); }), "envmap-test: warning: disk on fire\n");
  set_log_journal_prefix(true);
  EXPECT_EQ(captured_stderr([] { log_error("gone"); }), "<3>gone\n");
}

TEST_F(Log, TheLevelFiltersAndParses) {
  set_log_journal_prefix(false);
  set_log_level(LogLevel::Warning);
  EXPECT_EQ(captured_stderr([] { log_info("quiet"); }), "");
  set_log_level(LogLevel::Debug);
  EXPECT_EQ(captured_stderr([] { log_debug("loud"); }), "envmap: debug: loud\n");
  EXPECT_EQ(parse_log_level("warn").value(), LogLevel::Warning);
  EXPECT_FALSE(parse_log_level("chatty"));
}

TEST_F(Log, AnEmbeddedNewlineCannotForgeASecondRecord) {
  set_log_journal_prefix(true);
  EXPECT_EQ(captured_stderr([] { log_info("driver says\n<3>fake error\r"); }), "<6>driver says <3>fake error \n");
}

TEST_F(Log, ALongProgramNameIsCut) {
  set_log_journal_prefix(false);
  set_log_program(std::string(100, 'p'));
  EXPECT_EQ(captured_stderr([] { log_info("x"); }), std::string(31, 'p') + ": info: x\n");
}

}  // namespace
}  // namespace envmap
