// The project's one log: one line per event on stderr (stdout stays the tools' output), filtered by
// level, Info and above by default. Under systemd (JOURNAL_STREAM set) each line starts with the
// sd-daemon priority prefix "<N>", so the journal records the level; elsewhere the line starts with
// the program's name and the level spelled out ("envmapd: warning: ..."). Every library logs through
// here (the GL layer's backend fallbacks and context losses, the daemon's events), so one
// --log-level and one format hold for all of them.
//
// Thread-safe: the level, the prefix and the program name may change while other threads log, and
// each line is one write(), so lines from the daemon's worker threads never interleave.
#pragma once

#include <string_view>

#include "common/result.h"

namespace envmap {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

// "debug", "info", "warning" (or "warn"), "error".
Result<LogLevel> parse_log_level(std::string_view name);

void set_log_level(LogLevel level);
LogLevel log_level();
// Forces (or suppresses) the "<N>" prefix; the default follows JOURNAL_STREAM.
void set_log_journal_prefix(bool on);
// The name that starts each line outside the journal; "envmap" until a program sets its own. At most
// 31 bytes are kept.
void set_log_program(std::string_view name);

void log(LogLevel level, std::string_view message);
inline void log_debug(std::string_view m) { log(LogLevel::Debug, m); }
inline void log_info(std::string_view m) { log(LogLevel::Info, m); }
inline void log_warning(std::string_view m) { log(LogLevel::Warning, m); }
inline void log_error(std::string_view m) { log(LogLevel::Error, m); }

}  // namespace envmap
