// Logging of the GL layer: stderr by default (never stdout, which belongs to the tools' output); the
// daemon redirects it to its own log with set_log_sink.
#pragma once

#include <functional>
#include <string_view>

namespace envmap::gl {

enum class LogLevel { Debug, Info, Warning, Error };

using LogSink = std::function<void(LogLevel, std::string_view message)>;

// Replaces the sink (nullptr restores stderr). Not thread-safe against concurrent log calls: set it
// once at start-up.
void set_log_sink(LogSink sink);
void log(LogLevel level, std::string_view message);

}  // namespace envmap::gl
