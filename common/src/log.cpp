#include "common/log.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <mutex>
#include <string>

namespace envmap {

namespace {

std::atomic<int> g_level{static_cast<int>(LogLevel::Info)};
std::atomic<bool> g_journal{std::getenv("JOURNAL_STREAM") != nullptr};

// The program name, behind a mutex: it is set once at start-up but read on every line, possibly
// from another thread.
std::mutex g_program_mutex;
std::array<char, 32> g_program{"envmap"};

std::string program_name() {
  std::lock_guard lock(g_program_mutex);
  return std::string(g_program.data());
}

// sd-daemon(3) priorities: debug 7, info 6, warning 4, error 3.
const char* journal_prefix(LogLevel level) {
  switch (level) {
    case LogLevel::Debug: return "<7>";
    case LogLevel::Info: return "<6>";
    case LogLevel::Warning: return "<4>";
    case LogLevel::Error: return "<3>";
  }
  return "<6>";
}

const char* level_word(LogLevel level) {
  switch (level) {
    case LogLevel::Debug: return "debug: ";
    case LogLevel::Info: return "info: ";
    case LogLevel::Warning: return "warning: ";
    case LogLevel::Error: return "error: ";
  }
  return "";
}

}  // namespace

Result<LogLevel> parse_log_level(std::string_view name) {
  if (name == "debug") return LogLevel::Debug;
  if (name == "info") return LogLevel::Info;
  if (name == "warning" || name == "warn") return LogLevel::Warning;
  if (name == "error") return LogLevel::Error;
  return Error{"unknown log level '" + std::string(name) + "' (debug, info, warning, error)"};
}

void set_log_level(LogLevel level) { g_level.store(static_cast<int>(level)); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }
void set_log_journal_prefix(bool on) { g_journal.store(on); }

void set_log_program(std::string_view name) {
  std::lock_guard lock(g_program_mutex);
  const size_t n = std::min(name.size(), g_program.size() - 1);
  std::copy_n(name.data(), n, g_program.data());
  g_program[n] = '\0';
}

void log(LogLevel level, std::string_view message) {
  if (static_cast<int>(level) < g_level.load()) return;
  std::string line;
  line.reserve(message.size() + 48);
  if (g_journal.load()) {
    line += journal_prefix(level);
  } else {
    line += program_name();
    line += ": ";
    line += level_word(level);
  }
  // One line per record: an embedded newline (a driver message) must not forge a second record.
  for (char c : message) line += (c == '\n' || c == '\r') ? ' ' : c;
  line += '\n';
  // One write() per line, so lines from different threads cannot interleave.
  const char* p = line.data();
  size_t left = line.size();
  while (left > 0) {
    const ssize_t n = ::write(STDERR_FILENO, p, left);
    if (n <= 0) return;  // stderr gone: nothing better to do with a log line
    p += n;
    left -= static_cast<size_t>(n);
  }
}

}  // namespace envmap
