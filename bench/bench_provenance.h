// Where a benchmark's figures came from, printed at the top of its markdown: the command line, the
// date (UTC), the git commit of the source tree, the CPU model and cores, the load when the run
// started (the machine may be shared), and the GL renderer the frames were drawn with.
#pragma once

#include <ostream>
#include <string>

namespace envmap::bench {

struct Provenance {
  std::string command;      // argv, each argument shell-quoted where it needs it
  std::string date_utc;     // "2026-12-25 14:40:01 UTC", when the run started
  std::string commit;       // git rev-parse --short HEAD of source_dir, "-dirty" if the tree has changes
  std::string cpu_model;    // /proc/cpuinfo's first "model name"
  int cpus = 0;             // its "processor" entries
  std::string load;         // /proc/loadavg's 1, 5 and 15 minute averages at the start
  std::string gl_renderer;  // gl::Context::describe() of the in-process renderer; set by the caller
};

// Everything but gl_renderer; fields that cannot be read are "unknown".
Provenance collect_provenance(int argc, char** argv, const std::string& source_dir);
void print_provenance(const Provenance& p, std::ostream& out);

}  // namespace envmap::bench
