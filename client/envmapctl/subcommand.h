// The scaffolding of an envmapctl subcommand that talks to the daemon, written once rather than in
// each command: registering it with its arguments, and beginning its body with a session (connect
// and say hello; on failure, the exit code open_session reported). A command is then its options and
// a body that takes the open client. Header-only: the bodies are the commands' own functions.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "cli.h"

namespace envmapctl {

// Runs `body(client)` on a fresh session and returns its exit code, or the connection's when no session
// could be opened (the error is already on stderr then).
template <class Body>
int with_session(const GlobalOptions& options, Body&& body) {
  int exit_code = kExitOk;
  std::optional<envmapd::Client> client = open_session(options, exit_code);
  if (!client) return exit_code;
  return std::forward<Body>(body)(*client);
}

// Registers subcommand `name` on `app`, with arguments of type Args for its options to fill; when it is
// chosen, `action` becomes run(client, args) on a session (with_session). Returns the subcommand, to add
// its options to, and its arguments (shared: the action holds them past this call).
template <class Args, class Run>
std::pair<CLI::App*, std::shared_ptr<Args>> add_session_command(CLI::App& app, Action& action, const std::string& name,
                                                                const std::string& description, Run run) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(name, description);
  cmd->callback([args, run, &action] {
    action = [args, run](const GlobalOptions& o) {
      return with_session(o, [&](envmapd::Client& client) { return run(client, *args); });
    };
  });
  return {cmd, args};
}

}  // namespace envmapctl
