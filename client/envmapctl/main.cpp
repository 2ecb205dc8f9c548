// envmapctl: a command-line client of envmapd. One subcommand per request kind; see --help, and
// client/README.md for the exit codes (0 ok, 1 daemon error, 2 usage, 3 cannot connect, 4 other).
#include "cli.h"

namespace {
std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace envmapctl;
  CLI::App app{"envmapctl: talk to envmapd, the environment-mapping render daemon"};
  app.footer(
      "Exit status: 0 ok; 1 the daemon answered with an error (printed on stderr as it came); 2 bad\n"
      "command line or input file; 3 cannot connect to the daemon; 4 any other failure (timeout,\n"
      "connection lost, broken reply, output file not written).");
  app.set_version_flag("--version", "envmapctl " ENVMAPD_VERSION);
  app.require_subcommand(1);
  GlobalOptions options;
  app.add_option(
      "--socket", options.socket,
      "envmapd's Unix socket (default: the first of " + join(envmapd::default_socket_paths()) + " that answers)");
  app.add_option("--tcp", options.tcp, "connect over TCP to HOST:PORT instead of the Unix socket");
  app.add_option("--timeout-ms", options.timeout_ms, "longest wait for each answer")->capture_default_str();
  app.fallthrough();  // global options may come after the subcommand too

  Action action;
  add_render_command(app, action);
  add_uvs_command(app, action);
  add_atlas_command(app, action);
  add_upload_commands(app, action);
  add_info_commands(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  return action ? action(options) : kExitUsage;
}
