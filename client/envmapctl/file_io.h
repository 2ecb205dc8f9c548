// Whole-file reads and writes for envmapctl's inputs and outputs; "-" is stdout for writes.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace envmapctl {

// The file's bytes, or nothing with `why` set ("cannot open x.png: No such file or directory").
std::optional<std::vector<uint8_t>> read_file(const std::string& path, std::string& why);
// Writes via a temporary file renamed into place, so a reader never sees half an image.
bool write_file(const std::string& path, std::span<const uint8_t> bytes, std::string& why);
bool write_file(const std::string& path, const std::string& text, std::string& why);

}  // namespace envmapctl
