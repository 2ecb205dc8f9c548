// The daemon's log: one line per event on stderr (stdout stays unused), filtered by level. Under
// systemd (JOURNAL_STREAM set) each line starts with the sd-daemon priority prefix "<N>", so the
// journal records the level; elsewhere the level is spelled out. The GL layer's log is routed here.
#pragma once

#include <string_view>

#include "geometry/result.h"

namespace envmap::server {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

// "debug", "info", "warning" (or "warn"), "error".
Result<LogLevel> parse_log_level(std::string_view name);

void set_log_level(LogLevel level);
LogLevel log_level();
// Forces (or suppresses) the "<N>" prefix; the default follows JOURNAL_STREAM.
void set_log_journal_prefix(bool on);
// Also takes envmap::gl's log, mapped level for level.
void route_gl_log();

void log(LogLevel level, std::string_view message);
inline void log_debug(std::string_view m) { log(LogLevel::Debug, m); }
inline void log_info(std::string_view m) { log(LogLevel::Info, m); }
inline void log_warning(std::string_view m) { log(LogLevel::Warning, m); }
inline void log_error(std::string_view m) { log(LogLevel::Error, m); }

}  // namespace envmap::server
