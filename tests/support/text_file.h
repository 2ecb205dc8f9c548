// The whole of a (log) file as a string; empty when it cannot be read.
#pragma once

#include <cstdio>
#include <string>

namespace envmap::test {

inline std::string read_text_file(const std::string& path) {
  std::string out;
  if (FILE* f = std::fopen(path.c_str(), "r")) {
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
    std::fclose(f);
  }
  return out;
}

}  // namespace envmap::test
