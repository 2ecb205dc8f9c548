// Whole files into memory, with a size cap checked before anything is allocated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/result.h"

namespace envmap::io {

// A compressed image file bigger than this is not a face or a panorama anyone means to load
// (a 16384^2 RGBA8 image, the decoders' limit, is 1 GiB raw and far less compressed).
inline constexpr size_t kMaxImageFileBytes = size_t{512} << 20;

// Reads a regular file. Errors name the path and say why (missing, not a regular file, larger than
// max_bytes, a read error with strerror's text).
Result<std::vector<uint8_t>> read_file_bytes(const std::string& path, size_t max_bytes = kMaxImageFileBytes);

}  // namespace envmap::io
