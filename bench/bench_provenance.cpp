#include "bench_provenance.h"

#include <array>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>

namespace envmap::bench {

namespace {

std::string quoted(const std::string& arg) {
  if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:,+") ==
                          std::string::npos)
    return arg;
  std::string q = "'";
  for (char c : arg) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The first line a shell command prints, "" when it fails or prints nothing.
std::string first_line_of(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
  if (!pipe) return "";
  std::array<char, 256> buf{};
  std::string line;
  if (std::fgets(buf.data(), buf.size(), pipe.get())) line = buf.data();
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  return line;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

}  // namespace

Provenance collect_provenance(int argc, char** argv, const std::string& source_dir) {
  Provenance p;
  for (int i = 0; i < argc; ++i) p.command += (i ? " " : "") + quoted(argv[i]);
  p.date_utc = utc_now();
  const std::string git = "git -C " + quoted(source_dir);
  p.commit = first_line_of(git + " rev-parse --short HEAD 2>/dev/null");
  if (p.commit.empty())
    p.commit = "unknown";
  else if (!first_line_of(git + " status --porcelain --untracked-files=no 2>/dev/null").empty())
    p.commit += "-dirty";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("processor", 0) == 0) ++p.cpus;
    if (p.cpu_model.empty() && line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) p.cpu_model = line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  if (p.cpu_model.empty()) p.cpu_model = "unknown";
  std::ifstream loadavg("/proc/loadavg");
  std::string one, five, fifteen;
  if (loadavg >> one >> five >> fifteen)
    p.load = one + " " + five + " " + fifteen;
  else
    p.load = "unknown";
  p.gl_renderer = "unknown";
  return p;
}

void print_provenance(const Provenance& p, std::ostream& out) {
  out << "- command: `" << p.command << "`\n"
      << "- date: " << p.date_utc << "\n"
      << "- commit: " << p.commit << "\n"
      << "- CPU: " << p.cpu_model << ", " << p.cpus << (p.cpus == 1 ? " core" : " cores") << " (load average " << p.load
      << " at the start: 1, 5, 15 minutes)\n"
      << "- GL renderer: " << p.gl_renderer << "\n\n";
}

}  // namespace envmap::bench
