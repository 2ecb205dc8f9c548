// What every envmapctl subcommand shares: the exit codes scripts rely on, the global options, and
// the connection with its error reporting.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "envmapd/client.h"

// CLI11 2.1 trips GCC 12's -Wnull-dereference inside its own headers (a false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

namespace envmapctl {

// Documented in envmapctl --help and client/README.md; never renumber.
enum ExitCode : int {
  kExitOk = 0,
  kExitDaemonError = 1,    // the daemon answered with an error (printed on stderr as it came)
  kExitUsage = 2,          // bad command line, or an input file that cannot be read or used
  kExitCannotConnect = 3,  // no daemon at the socket / TCP address
  kExitFailure = 4,        // anything else: timeout, connection lost, a broken reply, an output file
};

struct GlobalOptions {
  std::string socket;  // empty: envmapd::default_socket_path()
  std::string tcp;     // HOST:PORT; wins over --socket
  unsigned timeout_ms = 30000;
};

// Prints "envmapctl: <what>" on stderr and returns the exit code for the error's kind.
int report(const envmapd::Error& error);
int report_usage(const std::string& message);
int report_failure(const std::string& message);  // exit 4

// Connects and says hello; on failure reports and sets `exit_code`.
std::optional<envmapd::Client> open_session(const GlobalOptions& options, int& exit_code);

// A subcommand's body, run after the whole command line parsed.
using Action = std::function<int(const GlobalOptions&)>;

// Each registers one subcommand on `app`; `action` is set when the subcommand is chosen.
void add_render_command(CLI::App& app, Action& action);
void add_uvs_command(CLI::App& app, Action& action);
void add_upload_commands(CLI::App& app, Action& action);
void add_info_commands(CLI::App& app, Action& action);
void add_atlas_command(CLI::App& app, Action& action);

// 3 floats from a "--eye X Y Z" style option.
envmap::protocol::Vec3f vec3_of(const std::vector<float>& v);

}  // namespace envmapctl
