#include "gl/log.h"

#include <cstdio>
#include <string>
#include <utility>

namespace envmap::gl {
namespace {

LogSink& sink() {
  static LogSink s;
  return s;
}

const char* level_name(LogLevel level) {
  switch (level) {
    case LogLevel::Debug: return "debug";
    case LogLevel::Info: return "info";
    case LogLevel::Warning: return "warning";
    case LogLevel::Error: return "error";
  }
  return "?";
}

}  // namespace

void set_log_sink(LogSink s) { sink() = std::move(s); }

void log(LogLevel level, std::string_view message) {
  if (sink()) {
    sink()(level, message);
    return;
  }
  // Debug chatter stays quiet unless asked for: the tests and tools run with a clean stderr.
  if (level == LogLevel::Debug) return;
  std::fprintf(stderr, "envmap-gl %s: %.*s\n", level_name(level), static_cast<int>(message.size()), message.data());
}

}  // namespace envmap::gl
