// Paths and process helpers shared by the kiosk suites.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace kiosk_test {

// The source root (tests/CMakeLists.txt defines it for every test).
inline std::filesystem::path source_dir() { return ENVMAP_SOURCE_DIR; }
// ENVMAP_TEST_OUTPUT_DIR is <build>/test-output.
inline std::filesystem::path binary_dir() { return std::filesystem::path(ENVMAP_TEST_OUTPUT_DIR).parent_path(); }

inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::path(ENVMAP_TEST_OUTPUT_DIR) / "kiosk" / (name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

struct CommandResult {
  int status = -1;     // exit status, or -1 when it did not exit normally
  std::string output;  // stdout and stderr together
};

// Runs a shell command line, capturing its output.
inline CommandResult run(const std::string& command) {
  CommandResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline bool have_program(const std::string& name) { return run("command -v " + name + " >/dev/null").status == 0; }

}  // namespace kiosk_test
