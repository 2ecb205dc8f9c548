// envmapctl stats, resources, ping, info: what the daemon says about itself.
#include <chrono>
#include <cinttypes>
#include <cstdio>

#include "cli.h"
#include "subcommand.h"

namespace envmapctl {
namespace p = envmap::protocol;

namespace {

// Version 2's hello_reply says whether the daemon's GL backend is a fallback (SPEC.md §5.12).
bool fell_back(const p::HelloReply& h) { return h.version >= 2 && !h.capabilities.backend_fallback_reason.empty(); }

int run_stats(envmapd::Client& client) {
  envmapd::Expected<p::StatsReply> s = client.stats();
  if (!s) return report(s.error());
  // "name value" lines: easy to grep, to awk, or to read into a dict. The named counters, then
  // whatever else a version 3 daemon counts (names this envmapctl need not know).
  for (const p::StatsField& f : p::kStatsFields)
    std::printf("%s %" PRIu64 "\n", std::string(f.name).c_str(), (*s).*f.member);
  for (const p::StatsCounter& c : s->more) std::printf("%s %" PRIu64 "\n", c.name.c_str(), c.value);
  // Not a counter of get_stats but of the hello reply: 0 or 1, version 2 and later; the reason goes
  // to stderr, so the lines stay "name number".
  if (const p::HelloReply& h = *client.hello_reply(); h.version >= 2) {
    std::printf("backend_fallback %d\n", fell_back(h) ? 1 : 0);
    if (fell_back(h))
      std::fprintf(stderr, "envmapctl: warning: the daemon's GL backend is a fallback: asked for %s, running %s: %s\n",
                   std::string(p::backend_request_name(h.capabilities.requested_backend)).c_str(),
                   std::string(p::backend_name(h.capabilities.active_backend)).c_str(),
                   h.capabilities.backend_fallback_reason.c_str());
  }
  return kExitOk;
}

// Version 2 only: against a daemon that settled on version 1 the client refuses it (exit 2).
int run_resources(envmapd::Client& client) {
  envmapd::Expected<p::ResourcesReply> r = client.resources();
  if (!r) return report(r.error());
  // The fields of SPEC.md §5.16 in wire order, "name value" like stats.
  const std::pair<const char*, uint64_t> rows[] = {{"memory_budget", r->memory_budget},
                                                   {"memory_used", r->memory_used},
                                                   {"memory_peak", r->memory_peak},
                                                   {"meshes_bytes", r->meshes_bytes},
                                                   {"scene_bytes", r->scene_bytes},
                                                   {"input_bytes", r->input_bytes},
                                                   {"output_bytes", r->output_bytes},
                                                   {"memfd_bytes", r->memfd_bytes},
                                                   {"work_bytes", r->work_bytes},
                                                   {"over_budget_refusals", r->over_budget_refusals},
                                                   {"jobs_cancelled", r->jobs_cancelled},
                                                   {"clients_connected", r->clients_connected},
                                                   {"max_clients", r->max_clients},
                                                   {"peer_connections", r->peer_connections},
                                                   {"max_connections_per_peer", r->max_connections_per_peer},
                                                   {"connection_meshes", r->connection_meshes},
                                                   {"max_meshes_per_peer", r->max_meshes_per_peer},
                                                   {"memfd_frames_in_flight", r->memfd_frames_in_flight},
                                                   {"max_memfd_frames", r->max_memfd_frames},
                                                   {"hello_timeout_ms", r->hello_timeout_ms},
                                                   {"idle_timeout_ms", r->idle_timeout_ms}};
  for (const auto& [name, value] : rows) std::printf("%s %" PRIu64 "\n", name, value);
  return kExitOk;
}

int run_ping(envmapd::Client& client) {
  const auto start = std::chrono::steady_clock::now();
  const uint64_t payload = static_cast<uint64_t>(start.time_since_epoch().count());
  envmapd::Expected<uint64_t> echoed = client.ping(payload);
  if (!echoed) return report(echoed.error());
  if (echoed.value() != payload) return report_failure("pong carried a different payload than the ping");
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("pong in %.3f ms\n", ms);
  return kExitOk;
}

template <class T, class NameOf>
std::string join(const std::vector<T>& values, NameOf name_of) {
  std::string out;
  for (const T& v : values) out += (out.empty() ? "" : " ") + std::string(name_of(v));
  return out;
}

int run_info(envmapd::Client& client) {
  const p::HelloReply& h = *client.hello_reply();
  const p::Capabilities& c = h.capabilities;
  std::printf("server %s\nprotocol_version %u\nactive_backend %s\n", h.server_description.c_str(), h.version,
              std::string(p::backend_name(c.active_backend)).c_str());
  if (h.version >= 2) {  // "backend_fallback none", or the reason (which starts with a backend's name)
    std::printf("requested_backend %s\n", std::string(p::backend_request_name(c.requested_backend)).c_str());
    std::printf("backend_fallback %s\n", fell_back(h) ? c.backend_fallback_reason.c_str() : "none");
  }
  std::printf("modes %s\n", join(c.modes, p::render_mode_name).c_str());
  std::printf("formats %s\n", join(c.formats, p::image_format_name).c_str());
  std::printf("deliveries %s\n",
              join(c.deliveries, [](p::Delivery d) { return d == p::Delivery::Memfd ? "memfd" : "inline"; }).c_str());
  std::printf("backends %s\n", join(c.backends, p::backend_name).c_str());
  std::printf("max_frame_bytes %u\nmax_image_dimension %u\n", h.limits.max_frame_bytes, h.limits.max_image_dimension);
  return kExitOk;
}

// The four commands take no arguments: a table of name, help and body, registered in this order (the
// order of envmapctl --help).
struct InfoCommand {
  const char* name;
  const char* description;
  int (*run)(envmapd::Client&);
};
constexpr InfoCommand kInfoCommands[] = {
    {"stats", "print the daemon's counters, one \"name value\" per line", run_stats},
    {"resources", "print the daemon's memory budget and bounds, one \"name value\" per line (protocol v2)",
     run_resources},
    {"ping", "check the daemon answers; prints the round trip", run_ping},
    {"info", "print the daemon's version, capabilities and limits (its hello reply)", run_info},
};

}  // namespace

void add_info_commands(CLI::App& app, Action& action) {
  for (const InfoCommand& c : kInfoCommands)
    app.add_subcommand(c.name, c.description)->callback([run = c.run, &action] {
      action = [run](const GlobalOptions& o) { return with_session(o, run); };
    });
}

}  // namespace envmapctl
