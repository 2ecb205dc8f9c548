#include "file_io.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace envmapctl {

std::optional<std::vector<uint8_t>> read_file(const std::string& path, std::string& why) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    why = "cannot open " + path + ": " + std::strerror(errno);
    return std::nullopt;
  }
  std::vector<uint8_t> bytes;
  uint8_t chunk[65536];
  size_t n = 0;
  while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) bytes.insert(bytes.end(), chunk, chunk + n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) {
    why = "cannot read " + path;
    return std::nullopt;
  }
  return bytes;
}

bool write_file(const std::string& path, std::span<const uint8_t> bytes, std::string& why) {
  if (path == "-") {
    if (std::fwrite(bytes.data(), 1, bytes.size(), stdout) != bytes.size() || std::fflush(stdout) != 0) {
      why = "cannot write to stdout";
      return false;
    }
    return true;
  }
  const std::string temp = path + ".tmp";
  FILE* f = std::fopen(temp.c_str(), "wb");
  if (f == nullptr) {
    why = "cannot create " + temp + ": " + std::strerror(errno);
    return false;
  }
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !written || std::rename(temp.c_str(), path.c_str()) != 0) {
    why = "cannot write " + path + ": " + std::strerror(errno);
    std::remove(temp.c_str());
    return false;
  }
  return true;
}

bool write_file(const std::string& path, const std::string& text, std::string& why) {
  return write_file(path, std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()), why);
}

}  // namespace envmapctl
